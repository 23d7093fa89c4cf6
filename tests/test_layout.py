"""The package's shape: every module imports on its own, no imports hide inside
functions (they hid import circles), and modules stay small."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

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
