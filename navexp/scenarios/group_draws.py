"""The ``groups`` scene of a whole chunk of episodes drawn in two kernel calls.

``GroupsScenario.bodies`` draws each group with NumPy: its size
(``Generator.integers``, Lemire's rejection on 32-bit draws) and six arrays of its
members (angle, spread, jitter amplitude, frequency and phase, radius), about 500
us of Python per episode of 16 groups. :func:`draw_members` reads the same
numbers from each episode's PCG64 stream (:mod:`navexp.kernels.pcg64`); NumPy then
computes the members' offsets (square roots, cosines) on the whole chunk, as
``bodies`` does on each group; :func:`place_groups` places the groups and draws
their velocities, as ``CrowdScenario.sample`` goes on.
"""

import numpy as np

from navexp.kernels import pcg64
from navexp.kernels.jit import jit
from navexp.scenarios.crowd_draws import place_and_move, uniform_into

MEMBER_DRAWS = 6  # angle, spread, amplitude, frequency, phase, radius: in this order


@jit
def draw_members(streams, count, size_low, size_span, max_size, lows, spans):
    """Every episode's group sizes and member draws, in ``GroupsScenario.bodies``' order.

    Parameters
    ----------
    streams : ndarray of uint64, shape (E, 4)
        Each episode's newly seeded generator (``pcg64.stream_of`` words).
    count : int
        Groups per episode.
    size_low, size_span : int
        Sizes are ``Generator.integers(size_low, size_low + size_span + 1)``.
    max_size : int
        ``size_low + size_span``.
    lows, spans : ndarray, shape (MEMBER_DRAWS,)
        ``(low, high - low)`` of each member draw.

    Returns
    -------
    sizes : ndarray of int64, shape (E, count)
    draws : ndarray, shape (E, MEMBER_DRAWS, count * max_size)
        The members' draws, the episode's members consecutive, zero beyond them.
    states : ndarray of uint64, shape (E, 4)
        Each generator's stream after these draws (the doubles drawn next do not read
        a buffered 32-bit half).
    """
    episodes = streams.shape[0]
    sizes = np.zeros((episodes, count), dtype=np.int64)
    draws = np.zeros((episodes, MEMBER_DRAWS, count * max_size))
    states = streams.copy()
    for e in range(episodes):
        s_hi, s_lo, inc_hi, inc_lo = streams[e, 0], streams[e, 1], streams[e, 2], streams[e, 3]
        has_half, half = False, np.uint64(0)
        member = 0
        for g in range(count):
            size, s_hi, s_lo, has_half, half = pcg64.bounded(
                s_hi, s_lo, inc_hi, inc_lo, has_half, half, np.uint64(size_span)
            )
            size = size_low + np.int64(size)
            sizes[e, g] = size
            for k in range(MEMBER_DRAWS):
                s_hi, s_lo = uniform_into(
                    s_hi,
                    s_lo,
                    inc_hi,
                    inc_lo,
                    lows[k],
                    spans[k],
                    draws[e, k, member : member + size],
                )
            member += size
        states[e, 0], states[e, 1] = s_hi, s_lo
    return sizes, draws, states


@jit
def place_groups(states, sizes, offsets, radii, region, keep_out, keep_out_radius, speed, heading):
    """Centres, speeds and headings of every episode's groups, as ``CrowdScenario.sample``
    draws them after the bodies.

    Parameters
    ----------
    states : ndarray of uint64, shape (E, 4)
        :func:`draw_members`' streams.
    sizes : ndarray of int64, shape (E, n)
    offsets : ndarray, shape (E, D, 2)
        Each member's offset from its group's centre at ``t = 0``, members consecutive.
    radii : ndarray, shape (E, D)
    region, keep_out, keep_out_radius, speed, heading
        As for :func:`navexp.scenarios.crowd_draws.draw_crowds`.

    Returns
    -------
    centres : ndarray, shape (E, n, 2)
    speeds, headings : ndarray, shape (E, n)
    placed : ndarray of bool, shape (E,)
    """
    episodes, count = sizes.shape
    centres = np.zeros((episodes, count, 2))
    speeds = np.zeros((episodes, count))
    headings = np.zeros((episodes, count))
    placed = np.zeros(episodes, dtype=np.bool_)
    start = np.zeros(count + 1, dtype=np.int64)
    for e in range(episodes):
        for g in range(count):
            start[g + 1] = start[g] + sizes[e, g]
        members = start[count]
        placed[e], _, _ = place_and_move(
            states[e],
            region,
            offsets[e, :members],
            radii[e, :members],
            start,
            keep_out,
            keep_out_radius,
            speed,
            heading,
            centres[e],
            speeds[e],
            headings[e],
        )
    return centres, speeds, headings, placed
