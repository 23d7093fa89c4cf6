"""The code digest reads imports and docstrings from statements only: checked against a
walk over every node of the syntax tree (the plain reference)."""

import ast
import json

import pytest

from navexp import code_digest, imported_source
from navexp.errors import ConfigError

# imports and docstrings in every kind of block a statement can sit in
SOURCE = '''
"""Module docstring."""
import navexp.errors
from navexp import metrics
if metrics:
    from navexp.kernels import geometry
elif 1:
    import navexp.kernels.rng
else:
    from . import dubins
for _ in ():
    from .records import record
else:
    from navexp.kernels.pcg64 import seeded
while False:
    import navexp.kernels.sensing
try:
    from navexp.kernels.contact import crowdnav_contact
except ImportError:
    from navexp.kernels import separation
else:
    import navexp.kernels.jit
finally:
    from navexp.kernels.binding import bind
with open(__file__):
    from navexp.kernels.controllers import blocked_set
match 1:
    case 1:
        from navexp.kernels.crowds import orca
    case _:
        import navexp.kernels.crowds.linear
class Outer:
    """Class docstring."""
    if True:
        class Inner:
            """Inner docstring."""
            def method(self):
                """Method docstring."""
                from navexp.kernels.crowds import replay
    def f(self):
        """Function docstring."""
        try:
            pass
        except* ValueError:
            from navexp.kernels import escape
        async def g():
            """Coroutine docstring."""
            async with x:
                import navexp.kernels.orca_geometry
            async for _ in y:
                from navexp.kernels import stage_twice
        return lambda: "not a docstring"
'''

NAME = "navexp.kernels.episode"  # a module whose relative imports resolve in navexp.kernels


def reference_imports(name, tree):
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            source = code_digest._absolute(name, node.module, node.level)
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                found.add(sub if code_digest.module_file(sub) else source)
    return tuple(sorted(m for m in found if code_digest.module_file(m) is not None))


def reference_without_docstrings(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                if isinstance(body[0].value.value, str):
                    node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, annotate_fields=False, include_attributes=False)


def test_imports_in_every_kind_of_block_are_found():
    found = code_digest._imports(NAME, code_digest._written_imports(ast.parse(SOURCE)))
    assert found == reference_imports(NAME, ast.parse(SOURCE))
    assert len(found) == 19  # every import above names a navexp module of its own


def test_docstrings_in_every_kind_of_block_are_left_out():
    tree = ast.parse(SOURCE)
    code_digest._drop_docstrings(tree)
    text = ast.dump(tree, annotate_fields=False, include_attributes=False)
    assert text == reference_without_docstrings(ast.parse(SOURCE))
    assert text.count("docstring") == 1  # the lambda's string alone: it is no docstring


def test_every_package_module_reads_as_the_reference_reads_it():
    names = [
        ".".join(("navexp", *p.relative_to(imported_source.PACKAGE_DIR).with_suffix("").parts))
        for p in sorted(imported_source.PACKAGE_DIR.rglob("*.py"))
    ]
    names = [n.removesuffix(".__init__") for n in names]
    for name in names:
        tree = ast.parse(code_digest.module_file(name).read_text())
        assert code_digest.imports_of(name) == reference_imports(name, tree), name
        assert code_digest.normalised_source(name) == reference_without_docstrings(tree), name


def read_as_kept(text):
    """The imports of ``text`` (as module ``NAME``) and its normalised source, through the
    kept parse."""
    written, normalised = code_digest.parsed(text, "<test>")
    return code_digest._imports(NAME, written), normalised


@pytest.fixture
def syntax_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NAVEXP_CACHE_DIR", str(tmp_path))
    return tmp_path / "syntax"


def test_a_kept_parse_reads_as_the_reference(syntax_cache):
    want = (
        reference_imports(NAME, ast.parse(SOURCE)),
        reference_without_docstrings(ast.parse(SOURCE)),
    )
    assert read_as_kept(SOURCE) == want  # parsed, and kept
    (entry,) = syntax_cache.iterdir()
    assert read_as_kept(SOURCE) == want  # read from the entry
    kept = json.loads(entry.read_text())
    kept["normalised"] = "planted"
    entry.write_text(json.dumps(kept))
    assert read_as_kept(SOURCE)[1] == "planted"  # the entry is what is read
    edited = SOURCE + "import navexp.metrics\n"  # another text: another entry
    assert read_as_kept(edited) == (
        reference_imports(NAME, ast.parse(edited)),
        reference_without_docstrings(ast.parse(edited)),
    )
    assert len(list(syntax_cache.iterdir())) == 2


@pytest.mark.parametrize("damage", ["", "{", '{"imports": 3, "normalised": "x"}', "[1]"])
def test_a_damaged_entry_is_parsed_again_and_rewritten(syntax_cache, damage):
    want = read_as_kept(SOURCE)
    (entry,) = syntax_cache.iterdir()
    entry.write_text(damage)
    assert read_as_kept(SOURCE) == want
    assert json.loads(entry.read_text())["normalised"] == want[1]


def test_an_unwritable_cache_parses_every_time(tmp_path, monkeypatch):
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    monkeypatch.setenv("NAVEXP_CACHE_DIR", str(blocked))  # syntax/ cannot be made in it
    want = reference_without_docstrings(ast.parse(SOURCE))
    assert read_as_kept(SOURCE)[1] == want
    assert read_as_kept(SOURCE)[1] == want
    assert list(tmp_path.iterdir()) == [blocked]


def test_a_module_outside_the_package_is_refused_not_skipped():
    # skipping it would leave a fingerprint, or a kernel's folder, blind to its edits
    with pytest.raises(ConfigError, match="'mylab.straight' is not a module of"):
        code_digest.closure(["navexp.kernels.geometry", "mylab.straight"])
