"""The package's shape: every module imports on its own, no imports hide inside
functions (they hid import circles), and modules stay small."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from navexp.store import FORENSIC_KERNELS, ROW_SOURCES

PACKAGE = Path(__file__).resolve().parent.parent / "navexp"
MODULES = sorted(
    ".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")
    for p in PACKAGE.rglob("*.py")
)


def test_every_module_imports_in_a_fresh_process():
    # one process per module: an import circle shows only when its module is imported first
    code = "import importlib, sys; importlib.import_module(sys.argv[1])"
    failed = {}
    for name in MODULES:
        proc = subprocess.run([sys.executable, "-c", code, name], capture_output=True, text=True)
        if proc.returncode != 0:
            failed[name] = proc.stderr.strip().splitlines()[-1]
    assert not failed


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


def _imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def test_no_row_source_imports_a_forensic_kernel():
    # the forensic kernels are left out of the parts' fingerprint: were a row source to
    # use one, rows would depend on code the fingerprint does not see
    forensic = {"navexp." + k.removesuffix(".py").replace("/", ".") for k in FORENSIC_KERNELS}
    sources = [p for item in ROW_SOURCES for p in
               (sorted((PACKAGE / item).rglob("*.py")) if (PACKAGE / item).is_dir() else [PACKAGE / item])]  # fmt: skip
    offenders = {str(p.relative_to(PACKAGE)): sorted(_imported_modules(p) & forensic)
                 for p in sources if str(p.relative_to(PACKAGE)) not in FORENSIC_KERNELS}  # fmt: skip
    assert {k: v for k, v in offenders.items() if v} == {}
    assert len(sources) > 20 and forensic == {"navexp.kernels.escape"}


def test_the_import_check_sees_both_import_forms(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("from navexp.kernels import escape\nimport navexp.kernels.escape as e\n")
    assert "navexp.kernels.escape" in _imported_modules(path)
    path.write_text("import navexp.kernels.escape\n")
    assert "navexp.kernels.escape" in _imported_modules(path)
