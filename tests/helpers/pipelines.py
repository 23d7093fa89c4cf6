"""Running the shell entry points from tests (a subprocess each, from the project root)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run_cli(script, *args, env=None, check=True):
    """Run ``python pipelines/<script> args...`` from the project root."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "pipelines" / script), *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        timeout=600,
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"{script} {args} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
        )
    return proc


def smoke_sweep(tmp_path, *overrides):
    """``simulate.py -m debug=smoke <overrides>`` into ``tmp_path / "study"``: the study folder
    and the finished process."""
    study = tmp_path / "study"
    proc = run_cli(
        "simulate.py",
        "-m",
        "debug=smoke",
        *overrides,
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    )
    return study, proc
