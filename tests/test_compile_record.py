"""The benchmark's cold compile of each controller starts from an empty kernel cache of
its own (``compile_times``): measured after another controller in one cache, it would
load the kernels the two share and report a fraction of its own compile."""

import os
from pathlib import Path

from navexp.bench import benchmark


def test_each_controller_compiles_cold_in_an_empty_cache_of_its_own_then_loads_it(monkeypatch):
    calls = []

    def fake_probe(code, controller, env):
        # a stand-in for the probe's fresh process: it sees the cache as it is, then
        # fills it as a compile would
        cache = Path(env["NUMBA_CACHE_DIR"])
        calls.append((controller, code, cache, sorted(p.name for p in cache.iterdir())))
        (cache / f"{controller}.nbi").touch()
        return {"first_call_s": float(len(calls))}

    monkeypatch.setattr(benchmark, "probe", fake_probe)
    cold, warm, apart = benchmark.compile_times(["integrated", "vo"])

    assert [(c, code) for c, code, _, _ in calls] == [
        (c, code)
        for c in ("integrated", "vo")
        for code in (benchmark._COMPILE_PROBE, benchmark._COMPILE_PROBE, benchmark._APART_PROBE)
    ]
    caches = [cache for _, _, cache, _ in calls]
    seen = [files for _, _, _, files in calls]
    assert seen[0] == seen[2] == seen[3] == seen[5] == []  # cold and apart: an empty cache
    assert len(set(caches)) == 4  # of its own, not the other controller's nor cold's
    assert caches[1] == caches[0] and caches[4] == caches[3]  # the warm call: that same cache
    assert seen[1] == ["integrated.nbi"] and seen[4] == ["vo.nbi"]
    assert cold == {"integrated": {"first_call_s": 1.0}, "vo": {"first_call_s": 4.0}}
    assert warm == {"integrated": {"first_call_s": 2.0}, "vo": {"first_call_s": 5.0}}
    assert apart == {"integrated": {"first_call_s": 3.0}, "vo": {"first_call_s": 6.0}}
    assert not any(os.path.exists(c) for c in caches)  # removed afterwards
