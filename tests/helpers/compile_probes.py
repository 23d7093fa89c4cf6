"""Stand-ins for compiling a kernel, run by :func:`navexp.sim.kernel_warmup.compile_ahead`'s
processes (module level, so that a spawned process can import them): each leaves a
record in the point's ``study_dir``."""

import json
import os
import signal
import time
from pathlib import Path


def _record(cfg, **fields):
    folder = Path(cfg.study_dir)
    folder.mkdir(parents=True, exist_ok=True)
    ignored = signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    entry = {"pid": os.getpid(), "controller": cfg.controller.name, "sigint_ignored": ignored}
    entry.update(fields)
    (folder / f"{cfg.controller.name}-{os.getpid()}.json").write_text(json.dumps(entry))


def records(folder) -> list[dict]:
    """The records left in ``folder``."""
    return [json.loads(p.read_text()) for p in sorted(Path(folder).glob("*.json"))]


def compile_a_while(cfg):
    """Take 1.5 s, and say when."""
    start = time.time()
    time.sleep(1.5)
    _record(cfg, start=start, end=time.time())


def compile_failing(cfg):
    """Fail for VO, as a compile error would; take 0.1 s otherwise."""
    if cfg.controller.name == "vo":
        raise ValueError("cannot type this\nsecond line")
    time.sleep(0.1)
    _record(cfg)


def compile_forever(cfg):
    """Say it started, then take a minute."""
    _record(cfg, start=time.time())
    time.sleep(60)


def compile_killed(cfg):
    """Be killed for VO, as by the out-of-memory killer; take 0.1 s otherwise."""
    if cfg.controller.name == "vo":
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.1)
    _record(cfg)
