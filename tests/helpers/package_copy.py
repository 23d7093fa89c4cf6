"""A copy of the project (package, configs, entry points) to edit in a test, and the
``straight`` controller of docs/extending.md added to it."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from tests.helpers.pipelines import ROOT

GUIDE = ROOT / "docs" / "extending.md"


def copy_project(tmp_path: Path) -> Path:
    """``navexp/``, ``conf/`` and ``pipelines/`` copied under ``tmp_path / "project"``."""
    root = tmp_path / "project"
    for part in ("navexp", "conf", "pipelines"):
        shutil.copytree(ROOT / part, root / part, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def run_python(root: Path, *args, check=True, **env) -> subprocess.CompletedProcess:
    """``python args...`` in ``root`` with the copied package first on the path."""
    proc = subprocess.run(
        [sys.executable, *map(str, args)],
        cwd=root,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(root), **env},
        timeout=900,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"{args} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


def readme_blocks(heading: str = "## How to add a controller") -> list[str]:
    """The fenced code blocks of one section of docs/extending.md, in order."""
    text = GUIDE.read_text()
    section = text[text.index(heading) :]
    section = section[: section.index("\n## ", len(heading))]
    return re.findall(r"```[a-z]*\n(.*?)```", section, flags=re.S)


def edit(path: Path, old: str, new: str) -> None:
    """Replace the one occurrence of ``old`` in ``path`` by ``new``."""
    text = path.read_text()
    assert text.count(old) == 1, (path, old)
    path.write_text(text.replace(old, new))


def add_readme_controller(root: Path) -> None:
    """Add the guide's controller to the copied project, exactly as docs/extending.md says:
    ``# file: <path>`` blocks are new files; the registry block's two halves go with
    the registry's imports and into ``CONTROLLERS``."""
    for block in readme_blocks():
        first, _, body = block.partition("\n")
        if first.startswith("# file: "):
            path = root / first.removeprefix("# file: ").strip()
            assert not path.exists(), path
            path.write_text(body)
        elif first.startswith("# navexp/registry.py"):
            imports, _, entry = body.partition("# navexp/registry.py, in CONTROLLERS:\n")
            registry = root / "navexp" / "registry.py"
            edit(
                registry, "\n\n\nclass PlotStyle", "\n" + imports.strip() + "\n\n\nclass PlotStyle"
            )
            edit(registry, '}\n"""Controller name', entry.rstrip() + '\n}\n"""Controller name')
        else:
            raise AssertionError(f"a block of docs/extending.md this test does not know: {first!r}")
