"""The memory plan's rows term (``navexp.sim.memory_plan.ROW_BYTES``) against what a
part's rows take at their peak, measured in a fresh process as ``simulate.py`` makes
a part: the episodes run (:func:`navexp.sim.batch.run_batch_with_traces`), then the
part written (:func:`navexp.study.sweep_point.write_rows`: the Arrow table, the rows
read back for their digest, Parquet)."""

from navexp.bench.benchmark import probe
from navexp.sim.memory_plan import ROW_BYTES

SMALL, LARGE = 20_000, 120_000

PEAKS = """
import dataclasses, json, sys, tempfile
from pathlib import Path
from navexp.bench.benchmark import study_config
from navexp.bench.peak_memory import peak_rss_mb
from navexp.sim.batch import run_batch_with_traces
from navexp.study.fingerprint import part_fingerprint
from navexp.study.sweep_point import write_rows
peaks = []
for n in map(int, sys.argv[1:]):
    cfg = study_config("integrated", 4, n)  # short episodes: the rows are what grows
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, max_time=5.0))
    rows = run_batch_with_traces(cfg).episodes
    with tempfile.TemporaryDirectory() as folder:
        write_rows(cfg, {}, part_fingerprint(cfg), rows, Path(folder) / "part.parquet")
    del rows
    peaks.append(peak_rss_mb())
print(json.dumps(peaks))
"""


def test_the_plan_counts_what_a_parts_rows_take_at_their_peak():
    # the second part's peak less the first's is what its extra episodes' rows took
    # (the first part's freed memory is used again); the plan must not count less, nor
    # so much more that it refuses runs that fit
    small, large = probe(PEAKS, str(SMALL), str(SMALL), str(LARGE))[1:]
    per_row = (large - small) * 2**20 / (LARGE - SMALL)
    assert per_row <= ROW_BYTES <= 2 * per_row, per_row
