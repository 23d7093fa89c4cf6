"""The guide a reader uses without the source (issue "A tool a reader can use without the
source"): the README's key table equals the config, --help lists every key from the
declarations, a misspelled key gets the closest ones, a smoke run goes to a study of its
own, and a first run says it is compiling."""

import dataclasses
import math
import re

import pytest

from navexp import registry
from navexp.cli.help_page import help_page
from navexp.cli.hydra_store import CONFIG_DIR, CONFIG_ERRORS, error_line, preflight
from navexp.kernels.jit import is_cached
from navexp.run_config import GROUP_CLASSES, config_from_dict, validate
from navexp.sim.batch import batch_kernel, run_batch
from navexp.sim.kernel_warmup import compile_kernels
from navexp.sim.scenario import scenario_of
from tests.helpers.pipelines import ROOT


def readme_keys() -> list[tuple[str, str]]:
    """``(key, default)`` of the README's key table (rows ``| `key` | default | unit |``)."""
    text = (ROOT / "README.md").read_text()
    table = text[text.index("| key | default | unit | meaning |") :].split("\n\n")[0]
    rows = [r for r in table.splitlines()[2:] if r.startswith("| `")]
    return [tuple(c.strip().strip("`") for c in r.strip("|").split("|")[:2]) for r in rows]


def declared_default(key: str):
    """The default of ``group.field`` in the first config class of its group that has it."""
    if "." not in key:  # a top-level key
        return {"study": "default"}[key]
    group, name = key.split(".", 1)
    for cls in GROUP_CLASSES[group]:
        for f in dataclasses.fields(cls):
            if f.name == name:
                return f.default
    raise AssertionError(f"README key {key} is no config key")


def as_value(text: str):
    return {"null": None, "true": True, "false": False}.get(text, text)


def test_the_readme_key_table_is_the_config():
    rows = readme_keys()
    assert len(rows) >= 20
    for key, default in rows:
        expected = declared_default(key)
        got = as_value(default)
        if isinstance(expected, bool) or expected is None or isinstance(expected, str):
            assert got == expected, key
        else:
            assert math.isclose(float(got), float(expected)), key


def test_the_readme_key_check_can_fail():
    assert declared_default("controller.heading_rule") == "reachable"
    assert as_value("nearest") != declared_default("controller.heading_rule")


def test_help_lists_every_key_with_its_default_and_meaning():
    page = help_page(CONFIG_DIR)
    for group in ("robot", "sensor", "sim"):
        for f in dataclasses.fields(GROUP_CLASSES[group][0]):
            assert re.search(rf"^  {group}\.{f.name} = \S+ +\S", page, re.M), f.name
    for name, entry in registry.CONTROLLERS.items():
        assert f"controller={name} (drives robot=" in page
        for f in dataclasses.fields(entry.config):
            if f.name != "name":
                assert re.search(rf"^  controller\.{f.name} = ", page, re.M), (name, f.name)
    assert "schema" not in page  # Hydra's internal groups are not options
    assert "  sim.dt = 0.1" in page and "sampling period" in page


def test_help_is_the_page_and_exits_0(capsys):
    with pytest.raises(SystemExit) as stop:
        preflight(["--help"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == help_page(CONFIG_DIR)


@pytest.mark.parametrize("argv, match", [
    (["controler=vo"], r"^controler: unknown key: did you mean controller\?$"),
    (["sim.episode=10"], r"^sim.episode: unknown key: did you mean sim.episodes or sim.trace_episodes\?$"),
    (["controller.look_ahed=2"], r"^controller.look_ahed: unknown key: did you mean controller.look_ahead\?$"),
    (["-m", "controller=integrated,vo", "controller.look_ahead=2"],
     r"^controller.look_ahead: not a key of controller=vo; controller=integrated has it: choose "
     r"it \(controller=integrated\), or in a sweep over several, set the key in a command of its "
     r"own \(README, 'Your own study'\)$"),
    (["scenario.dataset=eth"],
     r"^scenario.dataset: not a key of scenario=crowd,groups; scenario=pedestrians has it: choose "
     r"it \(scenario=pedestrians\), or in a sweep"),
    (["-m", "experiment=quickstart", "--cfg", "job"],
     r"^-m with --cfg: Hydra shows one point's config, not a sweep's; drop -m"),
])  # fmt: skip
def test_a_misspelled_key_gets_the_closest_ones(tmp_path, argv, match):
    # the line the shell prints (navexp.cli.hydra_store.error_line), before anything runs
    flags = argv[:1] if argv[0] == "-m" else []
    with pytest.raises(CONFIG_ERRORS) as err:
        preflight([*flags, f"study_dir={tmp_path / 'study'}", *argv[len(flags) :]])
    assert re.search(match, error_line(err.value))
    assert not (tmp_path / "study").exists()


def test_a_smoke_run_goes_to_a_study_of_its_own():
    runs = preflight(["-m", "experiment=crowdnav", "debug=smoke"])
    assert {r.study_dir for r in runs} == {str(ROOT / "outputs/studies/smoke/crowdnav")}
    (run,) = preflight(["debug=smoke", "study=mine"])
    assert run.study_dir == str(ROOT / "outputs/studies/smoke/mine")
    (run,) = preflight(["experiment=crowdnav"])
    assert run.study_dir == str(ROOT / "outputs/studies/crowdnav")


def test_a_run_compiles_first_only_where_the_kernel_is_not_cached(tmp_path, monkeypatch):
    cfg = validate(config_from_dict({"sim": {"episodes": 2, "progress": False}}))
    run_batch(cfg)
    said = []
    assert compile_kernels(cfg, say=said.append) is None and said == []  # cached: silent
    monkeypatch.setenv("NAVEXP_CACHE_DIR", str(tmp_path))  # an empty cache
    assert not is_cached(batch_kernel(cfg, scenario_of(cfg)).kernel.episode)
