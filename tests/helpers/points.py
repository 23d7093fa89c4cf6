"""Sweep points and pre-flight refusals for the adversarial tests."""

import dataclasses

import pytest

from navexp.cli.hydra_store import CONFIG_ERRORS, preflight
from tests.helpers.configs import make_config
from tests.helpers.pipelines import ROOT

PEDESTRIANS = ROOT / "navexp" / "data" / "pedestrians" / "crowds_zara01.txt"


def point(tmp_path, controller="integrated", **sim):
    cfg = make_config(controller, episodes=sim.pop("episodes", 20), max_time=10.0, **sim)
    return dataclasses.replace(cfg, study_dir=str(tmp_path / "study"))


def refused(argv, tmp_path, match):
    """Pre-flight of ``simulate.py argv`` refuses with ``match`` and writes nothing."""
    study = tmp_path / "study"
    with pytest.raises(CONFIG_ERRORS, match=match):
        preflight([*argv, f"study_dir={study}"])
    assert not study.exists()
