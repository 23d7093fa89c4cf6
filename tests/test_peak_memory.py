"""The benchmark's peak memory is each probe's own (the study point, the libraries' floor,
the end-to-end run), whatever process starts the probe."""

import inspect

import numpy as np

from navexp.bench import peak_memory
from navexp.bench.benchmark import probe

REPORT = "\nimport json\nprint(json.dumps({'mb': peak_rss_mb()}))\n"


def test_a_probe_reports_its_own_peak_not_that_of_the_process_that_started_it():
    # Linux's ru_maxrss would give the child this process's peak, held here
    held = np.ones(300 * 2**20 // 8)
    child = probe(inspect.getsource(peak_memory) + REPORT)["mb"]
    assert child < 100 < held.nbytes / 2**20


def test_a_probe_reports_its_peak_after_the_memory_is_freed():
    # the high-water mark, not the memory held at the end
    touch = "data = b'x' * (200 * 2**20)\ndel data\n"
    child = probe(inspect.getsource(peak_memory) + touch + REPORT)["mb"]
    assert child >= 200
