"""Borrowing kernels (:func:`navexp.kernels.jit.jit_borrowing`): compiled without
reference counting, with the results of a counting kernel, and refused where that
would lose or double a reference."""

from dataclasses import replace

import numpy as np
import pytest
from numba.core.runtime import _nrt_python, rtsys

from navexp.config.groups import SimConfig
from navexp.kernels.binding import bind, unbound
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import N_METRICS, N_TRACE
from navexp.run_config import config_from_dict, max_steps, validate
from navexp.sim.batch import batch_kernel, run_chunk
from navexp.sim.chunk import sample_chunk
from navexp.sim.scenario import scenario_of
from tests.helpers.configs import make_config
from tests.helpers.crowds import crossing_cfg


def _weighted_sum(arrays, x):
    """Reads a tuple of arrays and writes into one of them, in loops that may end
    early: what a step's hook does (and enough that numba's pruning of reference
    counts leaves some in the counting build)."""
    weights, offsets, out = arrays
    total = 0.0
    for k in range(weights.shape[0]):
        total += weights[k] * x + offsets[k]
        if total > 1e300:
            break
    for k in range(offsets.shape[0]):
        if offsets[k] < 0.0:
            return -1.0
    out[0] = total
    return total


borrowed_sum = jit_borrowing(_weighted_sum)
counted_sum = jit(_weighted_sum)


weighted_sum = unbound  # bound below to each build


def _run_sums(n):
    arrays = (np.arange(5.0), np.ones(5), np.zeros(1))
    total = 0.0
    for i in range(n):
        total += weighted_sum(arrays, float(i))
    return total, arrays[2][0]


def _runner(kernel, name):
    """``_run_sums`` compiled with ``kernel`` as its ``weighted_sum``."""
    return jit(bind(_run_sums, dict(_run_sums.__globals__, weighted_sum=kernel), name))


run_borrowed = _runner(borrowed_sum, "run_borrowed")
run_counted = _runner(counted_sum, "run_counted")


def _ir(kernel):
    (compiled,) = kernel.overloads.values()  # compiled as a callee of a kernel
    return compiled.library.get_llvm_str()


def test_a_borrowing_kernel_counts_no_references_and_gives_the_same_results():
    assert run_borrowed(1000) == run_counted(1000)
    assert "NRT_incref" in _ir(counted_sum)
    assert "NRT_incref" not in _ir(borrowed_sum) and "NRT_decref" not in _ir(borrowed_sum)
    arrays = (np.arange(5.0), np.ones(5), np.zeros(1))  # from Python, as a test calls it
    assert borrowed_sum(arrays, 2.0) == counted_sum(arrays, 2.0) == arrays[2][0] == 25.0


@pytest.mark.parametrize(
    "cfg",
    [
        make_config("integrated", episodes=8),
        make_config("vo", episodes=8),
        replace(crossing_cfg("orca"), sim=SimConfig(episodes=8, max_time=10.0, progress=False)),
        replace(
            crossing_cfg("social_force"), sim=SimConfig(episodes=8, max_time=10.0, progress=False)
        ),
        validate(
            config_from_dict(
                {
                    "controller": {"name": "vo"},
                    "scenario": {"name": "pedestrians", "dataset": "zara1"},
                    "sim": {"episodes": 8, "max_time": 10.0, "progress": False},
                }
            )
        ),
    ],
    ids=[
        "integrated-linear",
        "vo-linear",
        "integrated-orca",
        "integrated-social_force",
        "vo-replay",
    ],
)
def test_a_chunk_of_episodes_frees_every_array_its_kernels_allocate(cfg):
    # the hooks of every period borrow their arrays: a reference they took without
    # giving back, or gave back without taking, shows as an array never freed or freed
    # more than once (numba's own counts of its allocations)
    scenario = scenario_of(cfg)
    kernel = batch_kernel(cfg, scenario)
    chunk = sample_chunk(cfg, scenario, np.arange(8))
    outcome, metrics = np.empty(8, np.int64), np.empty((8, N_METRICS))
    steps = max_steps(cfg) + 1
    traces = np.empty((2, steps, N_TRACE)), np.empty((2, steps, chunk.crowd.discs.shape[1], 4))
    run_chunk(kernel, chunk, outcome, metrics, *traces)  # compiled or loaded: not counted
    _nrt_python.memsys_enable_stats()
    try:
        before = rtsys.get_allocation_stats()
        run_chunk(kernel, chunk, outcome, metrics, *traces)
        after = rtsys.get_allocation_stats()
    finally:
        _nrt_python.memsys_disable_stats()
    assert after.mi_alloc - before.mi_alloc >= 8  # each episode's workspace at least
    assert after.mi_alloc - before.mi_alloc == after.mi_free - before.mi_free
    assert after.alloc - before.alloc == after.free - before.free


def _first_of(a, b):
    return a  # numba itself refuses to return an array from a tuple it was given


def _use_first(n):
    a = np.arange(float(n))
    return first_of(a, a)[0]


def _fresh(n):
    return np.zeros(n)


def _first_of_fresh(n):
    return fresh(n)[0]


def _use_fresh(n):
    return first_of_fresh(n)


def _allocates(n):
    return np.empty(n).shape[0]


def _use_allocates(n):
    return allocates(n)


first_of = jit_borrowing(_first_of)
fresh = jit(_fresh)
first_of_fresh = jit_borrowing(_first_of_fresh)
allocates = jit_borrowing(_allocates)


@pytest.mark.parametrize(
    "caller,refusal",
    [
        # its caller would release a reference the kernel never took
        (_use_first, r"_first_of: a borrowing kernel .* returns array"),
        # the array's reference would never be released
        (_use_fresh, r"_first_of_fresh: a borrowing kernel .* calls"),
        (_use_allocates, r"_allocates: a borrowing kernel .* allocates an array"),
    ],
    ids=["returns-an-array", "takes-an-array-from-a-call", "allocates"],
)
def test_a_borrowing_kernel_that_would_lose_or_double_a_reference_is_refused(caller, refusal):
    with pytest.raises(TypeError, match=refusal):
        jit(caller)(3)
