"""A part's fingerprint covers exactly the code that can change its rows (and numba's
cache the code each kernel runs): tested on copies of the package, edited."""

import json
import types

import pytest

from navexp import registry
from navexp.errors import ConfigError
from navexp.run_config import config_from_dict, validate
from navexp.study.fingerprint import part_fingerprint
from tests.helpers.package_copy import add_readme_controller, copy_project, edit, run_python

POINTS = {
    "integrated-crowd": {"controller": {"name": "integrated"}},
    "integrated-orca": {
        "controller": {"name": "integrated"},
        "scenario": {"name": "circle_crossing", "crowd_model": "orca"},
    },
    "vo-crowd": {"controller": {"name": "vo"}},
    "vo-pedestrians": {
        "controller": {"name": "vo"},
        "scenario": {"name": "pedestrians", "dataset": "zara1"},
    },
    "vo-groups": {"controller": {"name": "vo"}, "scenario": {"name": "groups"}},
    "orca-crowd": {"controller": {"name": "orca"}, "robot": {"model": "holonomic"}},
}
PROBE = """
import json, sys
from navexp.kernels.episode import episode_kernel
from navexp.registry import CONTROLLERS, CROWD_MODELS, ROBOT_MODELS
from navexp.run_config import config_from_dict, validate
from navexp.kernels.jit import kernel_digest
from navexp.study.fingerprint import part_fingerprint
points = json.loads(sys.argv[1])
out = {}
for name, point in points.items():
    cfg = validate(config_from_dict(point))
    kernel = episode_kernel(CONTROLLERS[cfg.controller.name].kernel,
                            CROWD_MODELS[cfg.scenario.crowd_model].kernel,
                            ROBOT_MODELS[cfg.robot.model].kernel)
    out[name] = {"part": part_fingerprint(cfg), "kernel": kernel_digest(kernel.episode.py_func)}
print(json.dumps(out))
"""


def fingerprints(root, points=POINTS) -> dict:
    """Part fingerprint and episode-kernel cache digest of each point, as the copy says."""
    proc = run_python(root, "-c", PROBE, json.dumps(points))
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def original(tmp_path_factory):
    root = copy_project(tmp_path_factory.mktemp("original"))
    return fingerprints(root)


def changed(before: dict, after: dict, what: str) -> set[str]:
    return {name for name in before if before[name][what] != after[name][what]}


def test_adding_a_controller_leaves_every_existing_part_and_kernel_current(tmp_path, original):
    root = copy_project(tmp_path)
    add_readme_controller(root)
    after = fingerprints(root, {**POINTS, "straight": {"controller": {"name": "straight"}}})
    assert changed(original, after, "part") == set()
    assert changed(original, after, "kernel") == set()
    assert after["straight"]["part"] not in {v["part"] for v in original.values()}


@pytest.mark.parametrize(
    "module, old, new",
    [
        (
            "kernels/episode.py",
            '"""One episode, period by period',
            '"""One episode, a period at a time',
        ),
        (
            "kernels/controllers/integrated.py",
            "    sensor = setup.sensor\n",
            "    sensor = setup.sensor  # the scanner's record\n",
        ),
        (
            "run_config.py",
            "def max_steps(cfg: Config) -> int:\n",
            "def max_steps(cfg: Config) -> int:\n    # periods before a timeout\n",
        ),
        (
            "scenarios/crowd.py",
            "from __future__ import annotations\n",
            "from __future__ import annotations  # postponed annotations\n\n\n",
        ),
    ],
)
def test_a_docstring_comment_or_layout_edit_leaves_every_part_current(
    tmp_path, original, module, old, new
):
    root = copy_project(tmp_path)
    edit(root / "navexp" / module, old, new)
    after = fingerprints(root)
    assert changed(original, after, "part") == set()
    assert changed(original, after, "kernel") == set()


def test_changing_one_controllers_law_makes_only_its_parts_stale(tmp_path, original):
    root = copy_project(tmp_path)
    edit(
        root / "navexp" / "kernels" / "controllers" / "blocked_set.py",
        "GRID_EPS = 1e-9",
        "GRID_EPS = 1e-8",
    )
    after = fingerprints(root)
    assert changed(original, after, "part") == {"integrated-crowd", "integrated-orca"}
    assert changed(original, after, "kernel") == {"integrated-crowd", "integrated-orca"}


@pytest.mark.parametrize(
    "module, old, new, stale",
    [
        (  # the ORCA crowd alone
            "kernels/crowds/orca.py",
            "    pad = c.orca_safety_space + c.orca_radius_buffer",
            "    pad = c.orca_safety_space + c.orca_radius_buffer + 1e-9",
            {"integrated-orca"},
        ),
        (  # ORCA's geometry: the ORCA crowd's and the ORCA robot's
            "kernels/orca_geometry.py",
            "RVO_EPSILON = 1e-5",
            "RVO_EPSILON = 1e-6",
            {"integrated-orca", "orca-crowd"},
        ),
        (  # the holonomic robot alone
            "kernels/robots/holonomic.py",
            "    return math.atan2(vy, vx), min(norm, setup.robot.speed), 0.0",
            "    return math.atan2(vy, vx), min(norm, 0.9 * setup.robot.speed), 0.0",
            {"orca-crowd"},
        ),
    ],
)
def test_changing_one_plugin_makes_only_its_parts_stale(
    tmp_path, original, module, old, new, stale
):
    root = copy_project(tmp_path)
    edit(root / "navexp" / module, old, new)
    after = fingerprints(root)
    assert changed(original, after, "part") == stale
    assert changed(original, after, "kernel") == stale


@pytest.mark.parametrize(
    "module, old, new",
    [
        ("kernels/sensing.py", "import math\n", "import math\n\nSENSING_VERSION = 2\n"),
        ("kernels/contact.py", "import math\n", "import math\n\nCONTACT_VERSION = 2\n"),
        ("kernels/episode.py", "import math\n", "import math\n\nLOOP_VERSION = 2\n"),
        ("kernels/parallel_loop.py", "import numba\n", "import numba\n\nPARALLEL_VERSION = 2\n"),
        ("sim/batch.py", "import time\n", "import time\n\nBATCH_VERSION = 2\n"),
        ("sim/chunk.py", "import json\n", "import json\n\nCHUNK_VERSION = 2\n"),
    ],
)
def test_changing_shared_machinery_makes_every_part_stale(tmp_path, original, module, old, new):
    root = copy_project(tmp_path)
    edit(root / "navexp" / module, old, new)
    after = fingerprints(root)
    assert changed(original, after, "part") == set(POINTS)
    if module.startswith("kernels/"):
        assert changed(original, after, "kernel") == set(POINTS)


EDIT_AFTER_IMPORT = (
    """
import pathlib, sys
import navexp
module = pathlib.Path(navexp.__file__).parent / sys.argv[2]
module.write_text(module.read_text().replace(sys.argv[3], sys.argv[4]))
"""
    + PROBE
)
# a constant the episode function reads from another module: numba's own cache key (the
# function's bytecode) is the same before and after this edit
RULES = 'COLLISION_RULES = ("exact", "crowdnav")', 'COLLISION_RULES = ("crowdnav", "exact")'


def test_an_edit_while_a_process_runs_leaves_its_digests_of_the_code_it_runs(tmp_path, original):
    root = copy_project(tmp_path)
    proc = run_python(root, "-c", EDIT_AFTER_IMPORT, json.dumps(POINTS), "config/groups.py", *RULES)
    during = json.loads(proc.stdout.strip().splitlines()[-1])  # imported before the edit
    assert changed(original, during, "part") == set()
    assert changed(original, during, "kernel") == set()
    after = fingerprints(root)  # a new process: the code as edited
    assert changed(original, after, "part") == set(POINTS)
    assert changed(original, after, "kernel") == set(POINTS)


CACHE_PROBE = """
import json, sys
from navexp import run_batch
from navexp.run_config import config_from_dict, validate
from navexp.sim.batch import batch_kernel
from navexp.sim.scenario import scenario_of
cfg = validate(config_from_dict({"controller": {"name": sys.argv[1]}, "sensor": {"beams": 30},
                                 "sim": {"episodes": 4, "max_time": 5.0, "progress": False}}))
rows = run_batch(cfg)
kernels = batch_kernel(cfg, scenario_of(cfg)).kernel.dispatchers()  # the episode, the loop
print(json.dumps({"misses": sum(sum(k.stats.cache_misses.values()) for k in kernels),
                  "hits": sum(sum(k.stats.cache_hits.values()) for k in kernels),
                  "steps": int(rows.steps.sum())}))
"""


@pytest.mark.slow
def test_numba_compiles_again_only_the_kernels_whose_code_changed(tmp_path):
    root = copy_project(tmp_path)
    cache = {"NAVEXP_CACHE_DIR": str(tmp_path / "cache"), "NUMBA_CACHE_DIR": ""}

    def run(controller):
        proc = run_python(root, "-c", CACHE_PROBE, controller, **cache)
        return json.loads(proc.stdout.strip().splitlines()[-1])

    cold = run("vo")
    assert cold["misses"] > 0
    add_readme_controller(root)  # a new controller, and another's law changed
    edit(
        root / "navexp" / "kernels" / "controllers" / "blocked_set.py",
        "GRID_EPS = 1e-9",
        "GRID_EPS = 1e-8",
    )
    warm = run("vo")
    assert warm["misses"] == 0 and warm["hits"] > 0, warm  # vo's kernels: from the cache
    assert warm["steps"] == cold["steps"]


def test_a_plugin_outside_the_package_is_refused(monkeypatch):
    outside = types.ModuleType("mylab.straight")  # a registry entry edited to point at it
    entry = registry.CONTROLLERS["vo"]._replace(kernel=outside)
    monkeypatch.setitem(registry.CONTROLLERS, "vo", entry)
    with pytest.raises(ConfigError, match="'mylab.straight' is not a module of the navexp"):
        part_fingerprint(validate(config_from_dict({"controller": {"name": "vo"}})))
