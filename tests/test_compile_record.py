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
        calls.append((controller, cache, sorted(p.name for p in cache.iterdir())))
        (cache / f"{controller}.nbi").touch()
        return {"first_call_s": float(len(calls))}

    monkeypatch.setattr(benchmark, "probe", fake_probe)
    cold, warm = benchmark.compile_times(["integrated", "vo"])

    assert [c for c, _, _ in calls] == ["integrated", "integrated", "vo", "vo"]
    (_, int_cold, seen_1), (_, int_warm, seen_2), (_, vo_cold, seen_3), (_, vo_warm, seen_4) = calls
    assert seen_1 == [] and seen_3 == []  # each cold call: an empty cache
    assert int_cold != vo_cold  # of its own, not the other controller's
    assert int_warm == int_cold and vo_warm == vo_cold  # the warm call: that same cache
    assert seen_2 == ["integrated.nbi"] and seen_4 == ["vo.nbi"]
    assert cold == {"integrated": {"first_call_s": 1.0}, "vo": {"first_call_s": 3.0}}
    assert warm == {"integrated": {"first_call_s": 2.0}, "vo": {"first_call_s": 4.0}}
    assert not any(os.path.exists(c) for c in (int_cold, vo_cold))  # removed afterwards
