"""The ``crowd`` scene of a whole chunk of episodes drawn in one kernel call.

``CrowdScenario.sample`` draws an episode with NumPy from the episode's generator:
radii, positions (:func:`navexp.scenarios.placement.place_bodies`), speeds,
headings and, for a reactive crowd, goals. Per episode that is a few dozen NumPy
calls on arrays of tens of numbers, about 70 us of Python. :func:`draw_crowds`
reads the same numbers from each episode's PCG64 stream
(:mod:`navexp.kernels.pcg64`): ``Generator.uniform(low, high, n)`` is ``n`` times
``low + (high - low) * double``. What follows the draws (cosines, the agents'
velocities) stays NumPy, on the whole chunk at once, so every number is computed
by the same operation as before.
"""

import numpy as np

from navexp.kernels import pcg64
from navexp.kernels.jit import jit, jit_borrowing
from navexp.scenarios.placement import place_stream


@jit_borrowing
def uniform_into(s_hi, s_lo, inc_hi, inc_lo, low, span, out):
    """``out[:] = Generator.uniform(low, low + span, len(out))`` from state ``s``; the
    state after the draws."""
    for i in range(out.shape[0]):
        s_hi, s_lo = pcg64.step(s_hi, s_lo, inc_hi, inc_lo)
        out[i] = low + span * pcg64.double(s_hi, s_lo)
    return s_hi, s_lo


@jit
def place_and_move(
    words,
    region,
    offsets,
    radii,
    start,
    keep_out,
    keep_out_radius,
    speed,
    heading,
    centres,
    speeds,
    headings,
):
    """The bodies placed from the stream ``words`` (``placement.place_stream``), then
    their speeds and headings drawn, as ``CrowdScenario.sample`` goes on after the
    bodies. Returns ``(placed, s_hi, s_lo)``: whether every body found a place, and then
    the stream's state after the draws."""
    x_min, x_max, y_min, y_max = region
    done, doubles = place_stream(
        words, x_min, x_max, y_min, y_max, offsets, radii, start, keep_out, keep_out_radius, centres
    )
    s_hi, s_lo, inc_hi, inc_lo = words[0], words[1], words[2], words[3]
    if done < start.shape[0] - 1:
        return False, s_hi, s_lo
    s_hi, s_lo = pcg64.skip(s_hi, s_lo, inc_hi, inc_lo, np.uint64(doubles))
    s_hi, s_lo = uniform_into(s_hi, s_lo, inc_hi, inc_lo, speed[0], speed[1], speeds)
    s_hi, s_lo = uniform_into(s_hi, s_lo, inc_hi, inc_lo, heading[0], heading[1], headings)
    return True, s_hi, s_lo


@jit
def draw_crowds(streams, count, radius, region, keep_out, keep_out_radius, speed, heading, goals):
    """Every episode's draws of ``CrowdScenario.sample``, in its order.

    Parameters
    ----------
    streams : ndarray of uint64, shape (E, 4)
        Each episode's generator as ``pcg64.stream_of`` words (newly seeded: no
        buffered 32-bit half).
    count : int
        Obstacles per episode (one disc each).
    radius, speed, heading : tuple of float
        ``(low, high - low)`` of each uniform draw.
    region : tuple of float
        ``(x_min, x_max, y_min, y_max)``: the centres' and the goals' bounds, m.
    keep_out : ndarray, shape (P, 2)
        Points no disc may come within ``keep_out_radius`` (m) of.
    keep_out_radius : float
    goals : bool
        Whether goals are drawn too (a reactive crowd's walkers).

    Returns
    -------
    radii, speeds, headings : ndarray, shape (E, count)
    centres : ndarray, shape (E, count, 2)
    targets : ndarray, shape (E, count, 2), or (E, 0, 2) without goals
    placed : ndarray of bool, shape (E,)
        False where a body found no clear position (that episode's other draws are not made).
    """
    episodes = streams.shape[0]
    x_min, x_max, y_min, y_max = region
    radii = np.zeros((episodes, count))
    speeds = np.zeros((episodes, count))
    headings = np.zeros((episodes, count))
    centres = np.zeros((episodes, count, 2))
    targets = np.zeros((episodes, count if goals else 0, 2))
    placed = np.zeros(episodes, dtype=np.bool_)
    offsets = np.zeros((count, 2))  # one disc per body, at its centre
    start = np.arange(count + 1)
    column = np.empty(count)
    for e in range(episodes):
        s_hi, s_lo, inc_hi, inc_lo = streams[e, 0], streams[e, 1], streams[e, 2], streams[e, 3]
        s_hi, s_lo = uniform_into(s_hi, s_lo, inc_hi, inc_lo, radius[0], radius[1], radii[e])
        words = np.array([s_hi, s_lo, inc_hi, inc_lo])
        done, s_hi, s_lo = place_and_move(
            words,
            region,
            offsets,
            radii[e],
            start,
            keep_out,
            keep_out_radius,
            speed,
            heading,
            centres[e],
            speeds[e],
            headings[e],
        )
        if not done:
            continue
        placed[e] = True
        if goals:  # x of every goal, then y
            s_hi, s_lo = uniform_into(s_hi, s_lo, inc_hi, inc_lo, x_min, x_max - x_min, column)
            for i in range(count):
                targets[e, i, 0] = column[i]
            s_hi, s_lo = uniform_into(s_hi, s_lo, inc_hi, inc_lo, y_min, y_max - y_min, column)
            for i in range(count):
                targets[e, i, 1] = column[i]
    return radii, speeds, headings, centres, targets, placed
