"""The package's shape: every module imports on its own, no import circle (also not
behind ``TYPE_CHECKING`` or inside a function), configurations import no kernel or
sampler, no code branches on a controller's name, and modules stay small."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from navexp import registry
from navexp.code_digest import imports_of, module_file
from navexp.metrics import BY_NAME, METRICS
from navexp.study.fingerprint import part_modules
from tests.helpers.configs import make_config

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "navexp"
MODULES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    for p in PACKAGE.rglob("*.py")
)


FORKED_IMPORTS = """
import importlib, json, os, sys, traceback
import hydra, matplotlib.pyplot, numba, numpy, omegaconf, pandas, pyarrow.parquet, scipy.stats
assert not [m for m in sys.modules if m.split(".")[0] == "navexp"]
children = {}
for name in sys.argv[1:]:
    pid = os.fork()
    if pid == 0:  # a process with no navexp module imported yet
        try:
            importlib.import_module(name)
        except BaseException:
            print(json.dumps([name, traceback.format_exc().splitlines()[-1]]), flush=True)
            os._exit(1)
        os._exit(0)
    children[pid] = name
failed = [children[pid] for pid, status in (os.wait() for _ in children) if status]
print(json.dumps(sorted(failed)))
"""


@pytest.mark.slow
def test_every_module_imports_in_a_fresh_process():
    # one process per module: an import circle shows only when its module is imported
    # first. Each is forked from one that imported the third-party libraries only (which
    # the children then need not import again, the slow part of a fresh process).
    proc = subprocess.run(
        [sys.executable, "-c", FORKED_IMPORTS, *MODULES], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    *errors, failed = proc.stdout.strip().splitlines()
    assert json.loads(failed) == [], errors


def import_circles(modules) -> list[list[str]]:
    """Strongly connected components of more than one module in the import graph."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in imports_of(v):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for m in modules:
        if m not in index:
            visit(m)
    return found


def test_no_import_circle_anywhere():
    # every import statement counts, TYPE_CHECKING blocks and function bodies included
    assert import_circles(MODULES) == []


def test_the_circle_check_finds_a_circle(tmp_path, monkeypatch):
    graph = {"a": ("b",), "b": ("c",), "c": ("a",), "d": ("a",)}
    monkeypatch.setattr(sys.modules[__name__], "imports_of", graph.__getitem__)
    assert import_circles(["d"]) == [["a", "b", "c"]]


def test_configurations_import_no_kernel_sampler_or_registry():
    config_modules = [m for m in MODULES if m.startswith("navexp.config")]
    assert len(config_modules) >= 5
    for name in config_modules:
        assert set(imports_of(name)) <= {"navexp.errors", *config_modules}, name


def test_following_a_config_from_an_entry_point_only_goes_down():
    # layers, lowest first: a module imports only from its own layer or lower ones
    layers = [
        "imported_source errors environment data code_digest metrics config contracts",
        "kernels",
        "scenarios",
        "registry",
        "run_config sim reference",
        "study",
        "analysis bench",
        "cli",
        "__init__",
    ]
    rank = {role: i for i, roles in enumerate(layers) for role in roles.split()}

    def role(module: str) -> str:
        parts = module.split(".")
        return parts[1] if len(parts) > 1 else "__init__"

    wrong = {
        (m, i)
        for m in MODULES
        for i in imports_of(m)
        if role(i) != "__init__" and rank[role(i)] > rank[role(m)]
    }
    assert wrong == set()


def _function_imports(tree: ast.AST) -> list[int]:
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for inner in ast.walk(node):
                if isinstance(inner, ast.Import | ast.ImportFrom):
                    lines.append(inner.lineno)
    return lines


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: p.name)
def test_no_import_inside_a_function_and_no_module_over_400_lines(path):
    text = path.read_text()
    assert _function_imports(ast.parse(text)) == []
    assert len(text.splitlines()) <= 400


def test_the_layout_check_finds_an_inner_import():
    assert _function_imports(ast.parse("def f():\n    import os\n")) == [2]


def name_branches(path: Path, names, shared=frozenset()) -> list[int]:
    """Lines of ``path`` that compare with, or key a dict by, one of ``names``; a name in
    ``shared`` (also another plugin's, as ``orca``, a controller and a crowd model) only
    where it is compared with an expression that names a controller."""
    lines = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            values = [node.left, *node.comparators]
            values += [
                e for v in values if isinstance(v, ast.Tuple | ast.List | ast.Set) for e in v.elts
            ]
            about_controller = "controller" in ast.unparse(node)
        elif isinstance(node, ast.Dict):
            values = [k for k in node.keys if k is not None]
            about_controller = False
        else:
            continue
        for v in values:
            if isinstance(v, ast.Constant) and v.value in names:
                if v.value not in shared or about_controller:
                    lines.append(node.lineno)
                    break
    return lines


def test_no_code_branches_on_a_controllers_name():
    # what differs by controller is in its own modules and its registry entry
    own = {
        module_file(m)
        for e in registry.CONTROLLERS.values()
        for m in (e.config.__module__, e.kernel.__name__)
    }
    own.add(module_file("navexp.registry"))
    files = [
        p for p in [*PACKAGE.rglob("*.py"), *(ROOT / "pipelines").glob("*.py")] if p not in own
    ]
    names = set(registry.CONTROLLERS)
    shared = names & {*registry.CROWD_MODELS, *registry.SCENARIOS, *registry.ROBOT_MODELS}
    found = {str(p.relative_to(ROOT)): name_branches(p, names, shared) for p in files}
    assert {k: v for k, v in found.items() if v} == {}


def test_the_branch_check_finds_branches(tmp_path):
    path = tmp_path / "m.py"
    path.write_text('a = x == "vo"\nb = c in ("integrated", "vo")\nd = {"vo": 1}\ne = "vo"\n')
    assert name_branches(path, {"vo", "integrated"}) == [1, 2, 3]
    path.write_text('a = cfg.controller.name == "orca"\nb = crowd_model == "orca"\n')
    assert name_branches(path, {"orca"}, {"orca"}) == [1]


def test_no_part_runs_forensic_or_analysis_code():
    # the escape search re-simulates stored episodes: it is in no part's fingerprint, so
    # no episode may run it
    for controller in registry.CONTROLLERS:
        modules = part_modules(make_config(controller))
        assert "navexp.kernels.escape" not in modules
        assert not [m for m in modules if m.split(".")[1] in ("analysis", "study", "cli")]


def test_the_readme_column_table_is_the_metrics_declaration():
    text = (ROOT / "README.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    table = [tuple(c.strip().strip("`") for c in line.strip("|").split("|")) for line in rows]
    declared = [(m.name, m.arrow, m.unit or "-", m.meaning) for m in METRICS]
    assert [r for r in table if r[0] in BY_NAME] == declared
