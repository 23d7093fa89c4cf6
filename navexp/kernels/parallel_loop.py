"""The parallel loops over episodes, which call their episode function through an address.

The batch kernel (:func:`run_episodes`) and the escape search (:func:`search_episodes`)
each run one compiled function per episode in a ``prange`` loop. Were that function a
global of the loop, numba would link its code, and the code of everything it calls,
into the loop, then optimise all of it and turn it into machine code twice more (for
the loop's parallel body and for the loop): about 6 s of a cold compile of 44 s. So
the function is an argument of the loop instead, of numba's first-class function
type (:class:`EpisodeLoop`): the loop is compiled without it, once per argument
types, and cached apart from it; the episode function is compiled (or loaded from
its own cache) when the loop is first called with it. One call per episode through
an address costs nothing measurable beside the episode's periods.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from numba import prange, types

from navexp.kernels.jit import jit, jit_parallel


def array_kind(value) -> tuple:
    """What sets the numba type of ``value``, if an array, as numba's ``typeof`` reads it
    (class, dtype, dimensions, C or F order, writeable); else its numba type."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        return (
            type(value),
            value.dtype,
            value.ndim,
            flags.c_contiguous,
            flags.f_contiguous,
            flags.writeable,
        )
    return (type(value), numba.typeof(value))


class EpisodeLoop:
    """``loop(*args)`` runs ``template(episode, *args)``, compiled for the types of ``args``.

    Parameters
    ----------
    template : function
        The loop: ``template(run_episode, *args)`` calls ``run_episode`` once per episode.
    episode : numba dispatcher
        The compiled episode function it calls.
    episode_types : callable
        The types of ``run_episode``'s arguments, from the types of ``args`` (a
        module-level function: it is part of the compiled loop's key).
    """

    def __init__(self, template, episode, episode_types: Callable[[tuple], tuple]):
        self.template = template
        self.episode = episode
        self.episode_types = episode_types
        self._loops: dict[tuple, object] = {}  # by array_kinds of the arguments

    def __call__(self, *args):
        return self.loop_for(*args)(self.episode, *args)

    def loop_for(self, *args):
        """The loop compiled for the types of ``args`` (compiled or loaded on first use).

        Looked up by what of each array sets its numba type (:func:`array_kind`), so
        that a call does not pay for ``numba.typeof``: about 1 ms a call with the
        records (570 us for the setup's nested record alone). The loop, compiled for
        those types alone, still checks the arguments' types when called.
        """
        key = tuple(array_kind(a) for a in args)
        loop = self._loops.get(key)
        if loop is None:
            arg_types = tuple(numba.typeof(a) for a in args)
            loop = self._loops[key] = compiled_loop(self.template, self.episode_types, arg_types)
        return loop

    def dispatchers(self) -> list:
        """The episode function and every loop compiled so far for its template (numba
        dispatchers, e.g. for their ``stats``)."""
        return [self.episode, *loops_of(self.template)]


_LOOPS: dict[tuple, object] = {}
"""The loops compiled in this process, by (template, episode_types, argument types)."""


def compiled_loop(template, episode_types, arg_types: tuple):
    """``template`` compiled for ``arg_types``, its first argument a first-class function of
    the types ``episode_types(arg_types)`` that returns nothing."""
    key = (template, episode_types, arg_types)
    if key not in _LOOPS:
        episode = types.FunctionType(types.void(*episode_types(arg_types)))
        _LOOPS[key] = jit_parallel(template, types.void(episode, *arg_types))
    return _LOOPS[key]


def loops_of(template) -> list:
    """The loops compiled so far in this process for ``template``."""
    return [loop for (t, _, _), loop in _LOOPS.items() if t is template]


@jit
def beam_trig(offsets):
    """Cosines and sines of the beam offsets (not in the parallel kernel: compiled apart)."""
    return np.cos(offsets), np.sin(offsets)


def run_episodes(
    run_episode,
    setups,
    all_params,
    offsets,
    anchors,
    discs,
    disc_group,
    walls,
    wall_discs,
    counts,
    track_x,
    track_y,
    t0,
    agents,
    poses,
    seeds,
    outcome,
    metrics,
    trace_robot,
    trace_obstacles,
    abort,
):
    """The batch kernel's loop (:func:`navexp.kernels.episode.episode_kernel`): every
    episode in parallel, each by ``run_episode``.

    Only arrays cross into the ``prange`` region (numba passes no tuples there):
    the records come as one-element arrays and the crowd as its arrays. ``abort``
    (one int64, set by another thread) ends every episode at its next period: the
    outputs are then incomplete and the caller discards them.
    """
    beam_cos, beam_sin = beam_trig(offsets)  # once per batch: per episode it cost 12%
    for e in prange(seeds.shape[0]):
        run_episode(
            np.int64(e),  # one type: typing sees int64, the parallel loop uint64 (two compiles)
            setups,
            all_params,
            offsets,
            beam_cos,
            beam_sin,
            anchors,
            discs,
            disc_group,
            walls,
            wall_discs,
            counts,
            track_x,
            track_y,
            t0,
            agents,
            poses,
            seeds,
            outcome,
            metrics,
            trace_robot,
            trace_obstacles,
            abort,
        )


def episode_types(batch_types: tuple) -> tuple:
    """The types of the episode function's arguments, from those of the batch kernel's:
    the episode's index, then the beams' cosines and sines after the offsets."""
    beam_trig_type = types.float64[::1]  # what numpy's cos and sin give in numba
    return (types.int64, *batch_types[:3], beam_trig_type, beam_trig_type, *batch_types[3:])


def search_episodes(
    search_episode,
    setups,
    controls,
    search,
    anchors,
    discs,
    disc_group,
    walls,
    wall_discs,
    counts,
    track_x,
    track_y,
    t0,
    agents,
    seeds,
    poses,
    traces,
    steps_taken,
    lookback,
    horizon,
    out,
):
    """The escape search's loop (:func:`navexp.kernels.escape.escape_kernel`): every
    episode's search in parallel, each by ``search_episode``."""
    for e in prange(seeds.shape[0]):
        search_episode(
            np.int64(e),  # one type (see run_episodes)
            setups,
            controls,
            search,
            anchors,
            discs,
            disc_group,
            walls,
            wall_discs,
            counts,
            track_x,
            track_y,
            t0,
            agents,
            seeds,
            poses,
            traces,
            steps_taken,
            lookback,
            horizon,
            out,
        )


def search_episode_types(loop_types: tuple) -> tuple:
    """The types of the escape search's arguments: the episode's index, then the loop's."""
    return (types.int64, *loop_types)
