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
from navexp.study.sweep_point import run_point


def threads_per_job(requested: int) -> int:
    """numba threads for this job: ``sim.threads`` or cores / concurrent jobs (at least 1)."""
    if requested > 0:
        return requested
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    jobs = 1
    if is_multirun():
        n_jobs = HydraConfig.get().launcher.get("n_jobs", 1)
        jobs = cores if n_jobs is None or n_jobs < 1 else n_jobs
    return max(1, cores // max(1, jobs))


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> str:
    """One job: typed config, thread count, simulate or skip, write the part."""
    config = to_config(cfg)
    threads = threads_per_job(config.sim.threads)
    config = dataclasses.replace(config, sim=dataclasses.replace(config.sim, threads=threads))
    label = " ".join(HydraConfig.get().overrides.task) or config.study
    bar = tqdm(
        total=config.sim.episodes,
        desc=label,
        unit="ep",
        disable=not config.sim.progress,
        mininterval=1.0,
        file=sys.stderr,
    )
    try:
        status, path = run_point(config, resolved_dict(cfg), progress=bar.update)
    finally:
        bar.close()
    print(f"navexp: {status} {path}", flush=True)
    return status


if __name__ == "__main__":
    sys.exit(run_cli(main, check=lambda: preflight(sys.argv[1:])))
