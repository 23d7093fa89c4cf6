"""Running the shell entry points from tests (a subprocess each, from the project root)."""

import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def default_sigint() -> None:
    """In a child before exec (``preexec_fn``): SIGINT as a terminal sends it, not ignored.
    A shell starts a background job (``python -m pytest &``) with SIGINT ignored, and the
    commands a test starts would inherit that: Ctrl-C would then never reach them."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_cli(script, *args, env=None, check=True):
    """Run ``python pipelines/<script> args...`` from the project root; Hydra's run and
    sweep folders go to a temporary folder unless the test names them (no test writes
    into the project's ``outputs/runs``)."""
    args = [str(a) for a in args]
    scratch = Path(tempfile.mkdtemp(prefix="navexp-test-hydra-"))
    for key in ("hydra.run.dir", "hydra.sweep.dir"):
        if not any(a.startswith(f"{key}=") for a in args) and "--help" not in args:
            args.append(f"{key}={scratch / key.rsplit('.', 2)[1]}")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "pipelines" / script), *args],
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
