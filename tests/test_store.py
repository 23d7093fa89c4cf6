"""Results you can trust: parts named by what determines their rows, fingerprinted by
what computed them, verified on reading, extended rather than duplicated."""

import dataclasses
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from navexp.config.groups import SimConfig
from navexp.config.scenarios import PedestrianScenarioConfig
from navexp.errors import StudyError
from navexp.run_config import Config
from navexp.scenarios.pedestrians import dataset_path
from navexp.sim.chunk import episode_seeds
from navexp.study.store import part_key, part_path, part_state, read_study, trace_paths
from navexp.study.sweep_point import run_point
from tests.helpers.configs import make_config

ROOT = Path(__file__).resolve().parent.parent


def point(tmp_path, episodes=40, **sim):
    cfg = make_config("vo", episodes=episodes, max_time=20.0, **sim)
    return dataclasses.replace(cfg, study_dir=str(tmp_path / "study"))


def with_sim(cfg, **changes):
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, **changes))


def test_growing_episodes_runs_only_the_new_ones_into_the_same_part(tmp_path):
    small = point(tmp_path, episodes=40)
    assert run_point(small, {})[0] == "computed"
    large = with_sim(small, episodes=80)
    assert part_path(large) == part_path(small)
    assert run_point(large, {})[0] == "extended"
    fresh = dataclasses.replace(large, study_dir=str(tmp_path / "fresh"))
    run_point(fresh, {})
    grown = read_study(tmp_path / "study")
    assert len(grown) == 80 and grown.episode.is_unique
    assert sorted(Path(small.study_dir).glob("part-*")) == [part_path(large)]
    pd.testing.assert_frame_equal(grown, read_study(tmp_path / "fresh"))
    assert run_point(large, {})[0] == "skipped"
    assert run_point(small, {})[0] == "skipped"  # fewer asked than stored: nothing to do


def test_trace_count_names_no_part_and_more_traces_rerun_only_traces(tmp_path):
    cfg = point(tmp_path, episodes=12)
    run_point(cfg, {})
    rows = read_study(cfg.study_dir)
    traced = with_sim(cfg, trace_episodes=3)
    assert part_key(traced) == part_key(cfg)
    assert run_point(traced, {})[0] == "traced"
    robot = pd.read_parquet(trace_paths(traced)[0])
    assert sorted(robot.episode.unique()) == [0, 1, 2]
    pd.testing.assert_frame_equal(read_study(cfg.study_dir), rows)
    assert run_point(traced, {})[0] == "skipped"


def test_read_study_reads_each_part_once_and_names_what_is_not_one(tmp_path):
    cfg = point(tmp_path, episodes=10)
    run_point(cfg, {})
    study = Path(cfg.study_dir)
    (study / "notes.txt").write_text("my notes")
    (study / "old").mkdir()
    shutil.copy(part_path(cfg), study / "old" / part_path(cfg).name)
    with pytest.warns(UserWarning, match="not part files, ignored: notes.txt, old"):
        df = read_study(study)
    assert len(df) == 10 and df.episode.is_unique
    with pytest.raises(StudyError, match="no such study folder"):
        read_study(tmp_path / "nosuch")


def test_damaged_data_pages_are_found_recomputed_and_named(tmp_path):
    cfg = point(tmp_path, episodes=30)
    run_point(cfg, {})
    good = read_study(cfg.study_dir)
    path = part_path(cfg)
    data = bytearray(path.read_bytes())
    footer = int.from_bytes(data[-8:-4], "little") + 8
    middle = (len(data) - footer) // 2
    data[middle : middle + 64] = bytes(64)  # data pages, footer intact
    path.write_bytes(bytes(data))
    pq.read_metadata(path)  # the footer still reads: only the rows tell
    assert part_state(cfg)[0] == "damaged"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(StudyError, match=path.name):
            read_study(cfg.study_dir)
    assert run_point(cfg, {})[0] == "recomputed"
    pd.testing.assert_frame_equal(read_study(cfg.study_dir), good)


def test_a_part_by_other_code_is_stale_and_recomputed(tmp_path):
    cfg = point(tmp_path, episodes=10)
    run_point(cfg, {})
    path = part_path(cfg)
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    meta[b"navexp.fingerprint"] = b"0123456789abcdef-" + meta[b"navexp.fingerprint"].split(b"-")[1]
    pq.write_table(table.replace_schema_metadata(meta), path)
    assert part_state(cfg)[0] == "stale"
    with pytest.warns(
        UserWarning, match=r"stale part\(s\) left out: .*computed by other navexp code"
    ):
        with pytest.raises(StudyError, match="no current part"):
            read_study(cfg.study_dir)
    assert run_point(cfg, {})[0] == "recomputed"
    assert len(read_study(cfg.study_dir)) == 10


def pedestrian_point(tmp_path):
    """A point of 6 episodes among the pedestrians of a copy of ``hotel``, and the copy."""
    data = tmp_path / "scene.txt"
    shutil.copy(dataset_path("hotel"), data)
    scenario = PedestrianScenarioConfig(data_file=str(data))
    return dataclasses.replace(point(tmp_path, episodes=6), scenario=scenario), data


def move_one_pedestrian(data: Path) -> None:
    """Move the pedestrian of the file's 101st line half a metre."""
    lines = data.read_text().splitlines()
    fields = lines[100].split()
    fields[2] = str(float(fields[2]) + 0.5)
    data.write_text("\n".join(lines[:100] + [" ".join(fields)] + lines[101:]) + "\n")


def test_editing_a_pedestrian_file_makes_its_parts_stale(tmp_path):
    cfg, data = pedestrian_point(tmp_path)
    run_point(cfg, {})
    assert part_state(cfg)[0] == "complete"
    move_one_pedestrian(data)
    assert part_state(cfg)[0] == "stale"
    assert run_point(cfg, {})[0] == "recomputed"


def test_a_pedestrian_file_edited_while_its_point_runs_writes_no_part(tmp_path):
    cfg, data = pedestrian_point(tmp_path)
    # edited after the point's fingerprint, before its episodes read the recording
    with pytest.raises(StudyError, match="its data files changed while its episodes ran"):
        run_point(cfg, {}, before=lambda: move_one_pedestrian(data))
    assert not part_path(cfg).exists()
    assert run_point(cfg, {})[0] == "computed"
    assert part_state(cfg)[0] == "complete"


def test_python_and_hydra_values_are_the_same_config():
    a = Config(sim=SimConfig(max_time=30, episodes=4))
    b = Config(sim=SimConfig(max_time=30.0, episodes=4.0))
    assert a == b and isinstance(a.sim.max_time, float) and isinstance(b.sim.episodes, int)
    assert part_key(a) == part_key(b)
    seeds = [s.generate_state(1) for s in episode_seeds(a, np.arange(3))]
    assert seeds == [s.generate_state(1) for s in episode_seeds(b, np.arange(3))]


RUN = (
    "from navexp import run_batch; from navexp.run_config import Config; "
    "from navexp.config.groups import SensorConfig, SimConfig; "
    "from navexp.config.scenarios import ScenarioConfig; "
    "df = run_batch(Config(scenario=ScenarioConfig(density=0.1), sensor=SensorConfig(beams=90), "
    "sim=SimConfig(episodes=20, max_time=20.0, progress=False))); print(df.collision.sum(), df.steps.sum())"
)


@pytest.mark.slow
def test_an_edited_kernel_runs_at_once_without_deleting_caches(tmp_path):
    # the integrated controller's kernel is compiled into episode.py's kernel: editing
    # integrated.py alone used to leave numba's cache serving the old code
    package = tmp_path / "navexp"
    shutil.copytree(ROOT / "navexp", package, ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NAVEXP_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)

    def rows():
        out = subprocess.run(
            [sys.executable, "-c", RUN],
            env=env,
            cwd=tmp_path,
            check=True,
            capture_output=True,
            text=True,
        )
        return out.stdout.split()

    source = package / "kernels" / "controllers" / "blocked_set.py"
    original = source.read_text()
    before = rows()
    edited = original.replace(
        "    if hi < lo:\n        return\n", "    if True:  # edited\n        return\n"
    )
    assert edited != original
    source.write_text(edited)  # nothing is ever blocked: the robot runs into obstacles
    after_edit = rows()
    source.write_text(original)
    assert int(after_edit[0]) > int(before[0])
    assert rows() == before
