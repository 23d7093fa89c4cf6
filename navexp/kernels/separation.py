"""How close the crowd's members come to each other: the per-episode columns
``crowd_min_separation`` and ``crowd_collisions``.

Members are the obstacles' groups (a disc of the plain crowd, a group of discs, a
pedestrian or an agent; the discs of a group are consecutive); two discs of one
group never count. At each sample the separation of two present members is the
least ``|c_a - c_b| - r_a - r_b`` over their discs; a contact begins at a sample
where two members touch (separation <= 0) and did not at the previous sample.

Sweep and prune: the discs are kept sorted by x (an insertion sort of the last
sample's order, nearly linear as the crowd moves little in a period), and a
disc is compared only with those ahead of it closer in x than the smallest
separation so far (or a touch) allows, plus its and the largest radius.
"""

import math

import numpy as np

from navexp.kernels.jit import jit, jit_borrowing


@jit
def group_leads(obs):
    """The first disc of each disc's group (groups are consecutive), shape (D,)."""
    lead = np.zeros(obs.group.shape[0], dtype=np.int64)
    for i in range(1, obs.count):
        lead[i] = i if obs.group[i] != obs.group[i - 1] else lead[i - 1]
    return lead


@jit_borrowing
def crowd_separation(obs, last_touch, sample, order, lead):
    """The smallest member-member separation at this sample (m; inf with fewer than two
    members present) and the number of contacts begun at it.

    ``last_touch[a, b]`` (int, ``a < b`` the first discs of two groups; start at -2)
    is the last sample at which the two touched; updated here. ``order`` holds the
    disc indices (start: ``0..D-1``), left sorted by x for the next sample; ``lead``
    is :func:`group_leads`.
    """
    x, y, r, group = obs.x, obs.y, obs.radius, obs.group
    n = obs.count
    for a in range(1, n):  # insertion sort by x, absent discs last
        i = order[a]
        key = x[i] if r[i] > 0.0 else math.inf
        b = a - 1
        while b >= 0 and (x[order[b]] if r[order[b]] > 0.0 else math.inf) > key:
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = i
    present = 0
    r_max = 0.0
    while present < n and r[order[present]] > 0.0:
        r_max = max(r_max, r[order[present]])
        present += 1
    best = math.inf
    begun = 0
    for a in range(present):
        i = order[a]
        xi, yi, ri, gi = x[i], y[i], r[i], group[i]
        for b in range(a + 1, present):
            j = order[b]
            dx = x[j] - xi
            if dx > max(best, 0.0) + ri + r_max:
                break  # every disc further on is farther apart than best and not touching
            if group[j] == gi:
                continue
            dy = y[j] - yi
            d_sq = dx * dx + dy * dy
            reach = ri + r[j]
            if d_sq <= reach * reach:
                lo, hi = min(lead[i], lead[j]), max(lead[i], lead[j])
                if last_touch[lo, hi] < sample - 1:
                    begun += 1
                last_touch[lo, hi] = sample
            bound = best + reach  # the pair lowers the minimum only when nearer than this
            if bound > 0.0 and d_sq < bound * bound:
                best = min(best, math.sqrt(d_sq) - reach)
    return best, begun
