"""How close the crowd's members come to each other: the per-episode columns
``crowd_min_separation`` and ``crowd_collisions``.

Members are the obstacles' groups (a disc of the plain crowd, a group of discs, a
pedestrian or an agent; the discs of a group are consecutive); two discs of one
group never count. At each sample the separation of two present members is the
least ``|c_a - c_b| - r_a - r_b`` over their discs; a contact begins at a sample
where two members touch (separation <= 0) and did not at the previous sample.
"""

import math

from navexp.kernels.jit import jit


@jit
def crowd_separation(obs, last_touch, sample, present):
    """The smallest member-member separation at this sample (m; inf with fewer than two
    members present) and the number of contacts begun at it.

    ``last_touch[a, b]`` (int, ``a < b`` the first discs of two groups; start at -2)
    is the last sample at which the two touched; updated here. ``present`` is a
    scratch array of ``2 * obs.count`` ints.
    """
    x, y, r, group = obs.x, obs.y, obs.radius, obs.group
    n = 0
    lead = 0
    for i in range(obs.count):  # present discs, each with the first disc of its group
        if i > 0 and group[i] != group[i - 1]:
            lead = i
        if r[i] > 0.0:
            present[2 * n] = i
            present[2 * n + 1] = lead
            n += 1
    best = math.inf
    begun = 0
    for a in range(n):
        i = present[2 * a]
        xi, yi, ri, gi, lead_i = x[i], y[i], r[i], group[i], present[2 * a + 1]
        for b in range(a + 1, n):
            j = present[2 * b]
            if group[j] == gi:
                continue
            dx = x[j] - xi
            dy = y[j] - yi
            d_sq = dx * dx + dy * dy
            reach = ri + r[j]
            if d_sq <= reach * reach:
                lead_j = present[2 * b + 1]
                if last_touch[lead_i, lead_j] < sample - 1:
                    begun += 1
                last_touch[lead_i, lead_j] = sample
            bound = best + reach  # the pair lowers the minimum only when nearer than this
            if bound > 0.0 and d_sq < bound * bound:
                best = min(best, math.sqrt(d_sq) - reach)
    return best, begun
