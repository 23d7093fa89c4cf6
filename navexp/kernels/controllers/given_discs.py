"""The obstacles as the discs a controller given disc shapes sees (the VO baseline's
observation, :func:`navexp.kernels.controllers.velocity_obstacle.observe`): columns ``x,
y, vx, vy, r``, each group as its member discs or as its enclosing circle.

Discs of one group are consecutive in :class:`~navexp.kernels.records.Obstacles` and
share ``obs.group[i]``; groups are fixed for an episode.
"""

from navexp.kernels.enclosing_circle import enclosing_circle
from navexp.kernels.jit import jit_borrowing


@jit_borrowing
def single_discs(obs) -> bool:
    """Whether every group of ``obs`` is one disc (no two consecutive discs share a group):
    then :func:`present_discs` gives what :func:`group_discs` would. Groups are fixed for
    an episode, so the VO baseline's workspace asks once."""
    for i in range(1, obs.count):
        if obs.group[i] == obs.group[i - 1]:
            return False
    return True


@jit_borrowing
def present_discs(obs, out):
    """The present discs of ``obs`` as columns ``x, y, vx, vy, r`` of ``out``; their number."""
    n = 0
    for i in range(obs.count):
        if obs.radius[i] > 0.0:
            out[0, n] = obs.x[i]
            out[1, n] = obs.y[i]
            out[2, n] = obs.vx[i]
            out[3, n] = obs.vy[i]
            out[4, n] = obs.radius[i]
            n += 1
    return n


@jit_borrowing
def group_discs(members, obs, out):
    """The present groups of ``obs`` as columns ``x, y, vx, vy, r`` of ``out``, each as its
    member discs (``members``, or a group of one) or else its enclosing circle moving
    with the group's velocity; their number. A group is present when its first disc is."""
    ox, oy, ovx, ovy, orad, group = obs.x, obs.y, obs.vx, obs.vy, obs.radius, obs.group
    n_obs = obs.count
    n = 0
    i = 0
    while i < n_obs:
        j = i + 1
        while j < n_obs and group[j] == group[i]:
            j += 1
        if orad[i] <= 0.0:
            i = j
            continue
        if members or j - i == 1:
            for m in range(i, j):
                out[0, n] = ox[m]
                out[1, n] = oy[m]
                out[2, n] = ovx[m]
                out[3, n] = ovy[m]
                out[4, n] = orad[m]
                n += 1
        else:
            cx, cy, r = enclosing_circle(ox, oy, orad, i, j)
            out[0, n] = cx
            out[1, n] = cy
            out[2, n] = obs.group_vx[group[i]]
            out[3, n] = obs.group_vy[group[i]]
            out[4, n] = r
            n += 1
        i = j
    return n
