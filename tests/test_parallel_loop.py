"""The parallel loop calls the episode function it is given, once per episode, on every
thread, and is compiled once per argument types whatever function it is given."""

import numba
import numpy as np
from numba import prange, types

from navexp.kernels.parallel_loop import EpisodeLoop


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
