"""Run a sweep point (or, with -m, a whole sweep) and write its Parquet part.

    python pipelines/simulate.py -m experiment=quickstart
    python pipelines/simulate.py -m controller=integrated,vo scenario.density=0.02,0.05

Every sweep point is checked before any job starts (bad input: one line, exit 2).
A point whose part exists and is complete is skipped; sim.overwrite=true recomputes.
"""

import dataclasses
import os
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig
from tqdm import tqdm

from navexp.cli.hydra_store import is_multirun, preflight, resolved_dict, run_cli, to_config
from navexp.environment import usable_cores
from navexp.sim.kernel_warmup import compile_kernels
from navexp.sim.orphan_watch import end_with_sweep
from navexp.study.sweep_point import run_point


def threads_per_job(requested: int) -> int:
    """numba threads for this job: ``sim.threads`` or cores / concurrent jobs (at least 1)."""
    if requested > 0:
        return requested
    cores = usable_cores()
    jobs = 1
    if is_multirun():
        n_jobs = HydraConfig.get().launcher.get("n_jobs", 1)
        jobs = cores if n_jobs is None or n_jobs < 1 else n_jobs
    return max(1, cores // max(1, jobs))


def bar_position() -> int:
    """A line of its own for each concurrent job's progress bar (joblib runs jobs in
    separate processes that share the terminal)."""
    if not is_multirun():
        return 0
    n_jobs = HydraConfig.get().launcher.get("n_jobs", 1)
    jobs = os.cpu_count() if n_jobs is None or n_jobs < 1 else n_jobs
    return HydraConfig.get().job.num % max(1, jobs or 1)


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> str:
    """One job: typed config, thread count, simulate or skip, write the part."""
    end_with_sweep()  # in a worker: it ends if the sweep's process is killed
    config = to_config(cfg)
    threads = threads_per_job(config.sim.threads)
    config = dataclasses.replace(config, sim=dataclasses.replace(config.sim, threads=threads))
    label = " ".join(HydraConfig.get().overrides.task) or config.study
    bars = []

    def start() -> None:  # the point runs: compile first, then count episodes
        compile_kernels(config, say=lambda text: print(f"{text} [{label}]", flush=True))
        bars.append(
            tqdm(
                total=config.sim.episodes,
                desc=label,
                unit="ep",
                disable=not config.sim.progress,
                mininterval=1.0,
                file=sys.stderr,
                position=bar_position(),
            )
        )

    try:
        status, path = run_point(
            config, resolved_dict(cfg), progress=lambda n: bars[0].update(n), before=start
        )
    finally:
        for bar in bars:
            bar.close()
    print(f"navexp: {status} {path}", flush=True)
    return status


if __name__ == "__main__":
    sys.exit(run_cli(main, check=lambda: preflight(sys.argv[1:], compile_first=True)))
