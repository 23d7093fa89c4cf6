"""The parallel loop calls the episode function it is given, once per episode, on every
thread, and is compiled once per argument types whatever function it is given."""

import numba
import numpy as np
from numba import prange, types

from navexp.kernels.parallel_loop import EpisodeLoop, array_kind
from navexp.kernels.records import SETUP


def toy_loop(run_episode, scale, out):
    for e in prange(out.shape[0]):
        run_episode(np.int64(e), scale, out)


def toy_types(loop_types):
    return (types.int64, *loop_types)


@numba.njit
def squares(e, scale, out):
    out[e] += scale[0] * e * e  # += : an episode run twice, or not at all, shows


@numba.njit
def cubes(e, scale, out):
    out[e] += scale[0] * e * e * e


def test_each_loop_runs_its_own_episode_function_once_per_episode():
    numba.set_num_threads(2)  # the suite's machines have 2 cores at least
    scale = np.array([3.0])
    first, second = (
        EpisodeLoop(toy_loop, squares, toy_types),
        EpisodeLoop(toy_loop, cubes, toy_types),
    )
    e = np.arange(1001.0)
    for loop, expected in ((first, 3.0 * e**2), (second, 3.0 * e**3), (first, 3.0 * e**2)):
        out = np.zeros(e.size)
        loop(scale, out)
        np.testing.assert_array_equal(out, expected)
    assert first.loop_for(scale, out) is second.loop_for(scale, out)  # one compiled loop
    assert first.dispatchers()[0] is squares and second.dispatchers()[0] is cubes


def _arrays():
    """Arrays whose numba types differ in each way numba's typeof reads one, twice each
    (equal types, other objects), and a few that are not arrays."""
    readonly = np.arange(24.0).reshape(4, 6)
    readonly.flags.writeable = False
    made = [
        lambda: np.arange(24.0).reshape(4, 6),  # C
        lambda: np.asfortranarray(np.arange(24.0).reshape(4, 6)),  # F
        lambda: np.arange(48.0).reshape(4, 12)[:, ::2],  # neither
        lambda: readonly[:],  # read-only
        lambda: np.arange(24).reshape(4, 6),  # int64
        lambda: np.arange(24.0),  # 1-d
        lambda: np.zeros(1, SETUP),  # a record
        lambda: np.zeros(1, np.dtype([("a", np.float64)])),  # another record
        lambda: np.float64(2.0),
        lambda: 3,
    ]
    return [make() for make in made for _ in range(2)]


def test_arrays_of_one_kind_are_those_of_one_numba_type():
    # EpisodeLoop finds its loop by array_kind instead of numba.typeof (1 ms a call)
    values = _arrays()
    for a in values:
        for b in values:
            same_kind = array_kind(a) == array_kind(b)
            assert same_kind == (numba.typeof(a) == numba.typeof(b)), (a, b)


def test_a_loop_is_found_again_for_new_arrays_of_the_same_kind_without_typeof(monkeypatch):
    loop = EpisodeLoop(toy_loop, squares, toy_types)
    first = loop.loop_for(np.array([1.0]), np.zeros(3))
    typed = []
    monkeypatch.setattr(numba, "typeof", lambda value: typed.append(value))
    assert loop.loop_for(np.array([2.0]), np.zeros(5)) is first
    assert typed == []
