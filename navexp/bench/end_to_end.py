"""A whole study point end to end, stage by stage (``pipelines/benchmark.py
end_to_end_only=true``, JSON key ``end_to_end``; numbers, never asserted).

The point runs as ``simulate.py`` runs it (:func:`navexp.sim.batch.run_batch_with_traces`
and :func:`navexp.study.sweep_point.write_rows`, into a temporary folder), in a fresh
process on every core, after one small run of the same kernel so that compiling is
not counted. Each stage's seconds: scenario sampling, the episode kernel, the result
frame, and writing the part (Arrow table, rows digest, Parquet); with peak memory.
"""

from __future__ import annotations

from navexp.bench.benchmark import probe

_PROBE = """
import dataclasses, json, sys, tempfile, time
from pathlib import Path
from navexp.bench.benchmark import study_config
from navexp.bench.peak_memory import peak_rss_mb
from navexp.sim.batch import run_batch_with_traces
from navexp.study.fingerprint import part_fingerprint
from navexp.study.sweep_point import write_rows
controller, obstacles, episodes, chunk = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
cfg = study_config(controller, obstacles, episodes)
cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, chunk_size=chunk))
run_batch_with_traces(dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, episodes=2)))
clock = {}
began = time.perf_counter()
rows = run_batch_with_traces(cfg, clock=clock).episodes
with tempfile.TemporaryDirectory() as folder:
    written = time.perf_counter()
    write_rows(cfg, {}, part_fingerprint(cfg), rows, Path(folder) / "part.parquet")
    clock["write_s"] = time.perf_counter() - written
clock["total_s"] = time.perf_counter() - began
clock["peak_rss_mb"] = peak_rss_mb()
clock["steps"] = int(rows.steps.sum())
clock["success"] = float(rows.success.mean())
print(json.dumps(clock))
"""


def end_to_end(controller: str, obstacles: int, episodes: int, chunk_size: int = 256) -> dict:
    """Seconds per stage of one study point of ``episodes`` episodes among ``obstacles``
    discs (default crowd otherwise, 100 s max time), run in a fresh process."""
    rec = probe(_PROBE, controller, str(obstacles), str(episodes), str(chunk_size))
    rec["episodes_per_s"] = episodes / rec["total_s"]
    return {"controller": controller, "obstacles": obstacles, "episodes": episodes, **rec}
