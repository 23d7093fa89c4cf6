"""The plugin contracts: every registered plugin keeps its contract, and a plugin that
does not is refused in one line naming its file and the hook, before anything compiles."""

import types

import pytest

from navexp import contracts, registry
from navexp.errors import ConfigError
from navexp.kernels.controllers import velocity_obstacle
from navexp.kernels.jit import jit
from tests.helpers.package_copy import add_readme_controller, copy_project, edit, run_python


@pytest.mark.parametrize("name", list(registry.CONTROLLERS))
def test_every_controller_keeps_the_contract(name):
    entry = registry.CONTROLLERS[name]
    contracts.check_plugin(contracts.CONTROLLER, name, entry.kernel, entry.config)
    assert "d_safe" in entry.kernel.PARAMS.names


@pytest.mark.parametrize("name", list(registry.CROWD_MODELS))
def test_every_crowd_model_keeps_the_contract(name):
    contracts.check_plugin(contracts.CROWD_MODEL, name, registry.CROWD_MODELS[name].kernel)


def plugin(**hooks) -> types.ModuleType:
    """A controller module: VO's hooks, with ``hooks`` replaced (None: removed)."""
    module = types.ModuleType("navexp_test_plugin")
    module.__file__ = __file__
    for hook in ("PARAMS", "params", "workspace", "observe", "decide"):
        setattr(module, hook, getattr(velocity_obstacle, hook))
    for hook, value in hooks.items():
        if value is None:
            delattr(module, hook)
        else:
            setattr(module, hook, value)
    return module


def decide_without_seed(p, setup, x, y, theta, target_x, target_y, step, ws):
    return 0.0


@pytest.mark.parametrize("hooks, match", [
    ({"decide": None}, r"has no hook decide\(params, setup, x, y, theta, target_x"),
    ({"decide": decide_without_seed}, r"hook decide is not compiled: decorate it with"),
    ({"decide": jit(decide_without_seed)},
     r"hook decide takes 9 arguments \(p, setup, x, y, theta, target_x, target_y, step, ws\); "
     r"the contract has 10: decide\(params, setup, x, y, theta, target_x, target_y, seed, "),
    ({"params": None}, r"has no hook params\(run\) -> ndarray"),
    ({"PARAMS": None}, r"has no PARAMS \(numpy record dtype"),
])  # fmt: skip
def test_a_broken_controller_is_refused_in_one_line_naming_file_and_hook(hooks, match):
    with pytest.raises(ConfigError, match=r"^tests/test_contracts\.py: controller 'mine'") as err:
        contracts.check_plugin(contracts.CONTROLLER, "mine", plugin(**hooks))
    assert len(str(err.value).splitlines()) == 1
    assert err.match(match)


def test_a_controller_config_without_d_safe_is_refused():
    @__import__("dataclasses").dataclass(frozen=True)
    class NoSafety:
        name: str = "mine"

        def check(self, run):
            pass

    with pytest.raises(ConfigError, match=r"its config NoSafety has no field 'd_safe'$"):
        contracts.check_plugin(contracts.CONTROLLER, "mine", plugin(), NoSafety)


def test_a_broken_plugin_in_the_package_stops_the_import_in_one_line(tmp_path):
    root = copy_project(tmp_path)
    add_readme_controller(root)
    edit(root / "navexp" / "kernels" / "controllers" / "straight.py",
         "def decide(p, setup, x, y, theta, target_x, target_y, seed, step, ws):",
         "def decide(p, setup, x, y, theta, target_x, target_y, step, ws):")  # fmt: skip
    proc = run_python(root, "pipelines/simulate.py", "debug=smoke", check=False)
    assert proc.returncode != 0
    last = proc.stderr.strip().splitlines()[-1]
    assert (
        "navexp/kernels/controllers/straight.py: controller 'straight': hook decide takes 9" in last
    )


def test_a_conf_file_without_a_registry_entry_is_named_in_one_line(tmp_path):
    root = copy_project(tmp_path)
    (root / "conf" / "controller" / "straight.yaml").write_text(
        "defaults:\n  - /schema/controller/straight@_here_\n  - _self_\n"
    )
    proc = run_python(root, "pipelines/simulate.py", "debug=smoke", "controller=straight",
                      f"study_dir={tmp_path / 's'}", check=False)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines == [
        "navexp: error: controller=straight: conf/controller/straight.yaml exists but "
        f"navexp/registry.py has no entry 'straight' (it has {', '.join(registry.CONTROLLERS)}); "
        "add one "
        "(docs/extending.md: How to add a controller)"
    ]
