"""ORCA's geometry as the RVO2 library computes it (``Agent::computeNeighbors``,
``Agent::computeNewVelocity``, ``linearProgram1-3``), for every agent that avoids by ORCA:
the humans of the ``orca`` crowd model and the robot of the ``orca`` controller.

Van den Berg, Guy, Lin & Manocha, "Reciprocal n-body collision avoidance", ISRR 2011.
RVO2 computes in single precision; these kernels in double.
"""

import math

from navexp.kernels.jit import jit, jit_borrowing

RVO_EPSILON = 1e-5  # RVO2's tolerance for parallel lines
LINE_COLUMNS = 4  # point x, point y, direction x, direction y


@jit
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@jit
def linear_program1(lines, line_no, radius, opt_x, opt_y, direction_opt, res_x, res_y):
    """RVO2 ``linearProgram1``: the best point on line ``line_no`` within the speed
    circle and the half-planes before it: ``(feasible, x, y)``."""
    px, py, dx, dy = lines[line_no, 0], lines[line_no, 1], lines[line_no, 2], lines[line_no, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:
        return False, res_x, res_y  # the speed circle invalidates the line
    root = math.sqrt(disc)
    t_left = -dot - root
    t_right = -dot + root
    for i in range(line_no):
        denominator = _det(dx, dy, lines[i, 2], lines[i, 3])
        numerator = _det(lines[i, 2], lines[i, 3], px - lines[i, 0], py - lines[i, 1])
        if abs(denominator) <= RVO_EPSILON:
            if numerator < 0.0:
                return False, res_x, res_y  # parallel and on the wrong side
            continue
        t = numerator / denominator
        if denominator >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False, res_x, res_y
    if direction_opt:
        t = t_right if opt_x * dx + opt_y * dy > 0.0 else t_left
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    return True, px + t * dx, py + t * dy


@jit_borrowing
def linear_program2(lines, count, radius, opt_x, opt_y, direction_opt):
    """RVO2 ``linearProgram2``: the velocity nearest ``opt`` within the speed circle
    satisfying lines ``0..count-1``: ``(first failing line or count, x, y)``."""
    if direction_opt:
        res_x, res_y = opt_x * radius, opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        norm = math.sqrt(opt_x * opt_x + opt_y * opt_y)
        res_x, res_y = opt_x / norm * radius, opt_y / norm * radius
    else:
        res_x, res_y = opt_x, opt_y
    for i in range(count):
        if _det(lines[i, 2], lines[i, 3], lines[i, 0] - res_x, lines[i, 1] - res_y) > 0.0:
            ok, new_x, new_y = linear_program1(
                lines, i, radius, opt_x, opt_y, direction_opt, res_x, res_y
            )
            if not ok:
                return i, res_x, res_y
            res_x, res_y = new_x, new_y
    return count, res_x, res_y


@jit_borrowing
def linear_program3(lines, count, begin, radius, res_x, res_y, proj):
    """RVO2 ``linearProgram3`` (no obstacle lines): the velocity that minimises the
    largest violation of lines ``begin..count-1``; ``proj`` is a scratch buffer."""
    distance = 0.0
    for i in range(begin, count):
        pix, piy, dix, diy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        if _det(dix, diy, pix - res_x, piy - res_y) > distance:
            n_proj = 0
            for j in range(i):
                pjx, pjy, djx, djy = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3]
                determinant = _det(dix, diy, djx, djy)
                if abs(determinant) <= RVO_EPSILON:
                    if dix * djx + diy * djy > 0.0:
                        continue  # parallel, same direction
                    point_x, point_y = 0.5 * (pix + pjx), 0.5 * (piy + pjy)
                else:
                    s = _det(djx, djy, pix - pjx, piy - pjy) / determinant
                    point_x, point_y = pix + s * dix, piy + s * diy
                ux, uy = djx - dix, djy - diy
                norm = math.sqrt(ux * ux + uy * uy)
                proj[n_proj, 0] = point_x
                proj[n_proj, 1] = point_y
                proj[n_proj, 2] = ux / norm
                proj[n_proj, 3] = uy / norm
                n_proj += 1
            fail, new_x, new_y = linear_program2(proj, n_proj, radius, -diy, dix, True)
            if fail >= n_proj:  # else keep the previous result (cannot happen in principle)
                res_x, res_y = new_x, new_y
            distance = _det(dix, diy, pix - res_x, piy - res_y)
    return res_x, res_y


@jit_borrowing
def orca_line(px, py, vx, vy, r, ox, oy, ovx, ovy, o_r, inv_horizon, dt, lines, m):
    """Row ``m`` of ``lines``: the ORCA half-plane of an agent at ``(px, py)`` moving at
    ``(vx, vy)`` with respect to a neighbour (RVO2, agent-agent part)."""
    rel_x, rel_y = ox - px, oy - py
    rv_x, rv_y = vx - ovx, vy - ovy
    dist_sq = rel_x * rel_x + rel_y * rel_y
    combined = r + o_r
    combined_sq = combined * combined
    if dist_sq > combined_sq:
        w_x, w_y = rv_x - inv_horizon * rel_x, rv_y - inv_horizon * rel_y
        w_len_sq = w_x * w_x + w_y * w_y
        dot = w_x * rel_x + w_y * rel_y
        if dot < 0.0 and dot * dot > combined_sq * w_len_sq:  # project on the cut-off circle
            w_len = math.sqrt(w_len_sq)
            unit_x, unit_y = w_x / w_len, w_y / w_len
            dir_x, dir_y = unit_y, -unit_x
            scale = combined * inv_horizon - w_len
            u_x, u_y = scale * unit_x, scale * unit_y
        else:  # project on a leg
            leg = math.sqrt(dist_sq - combined_sq)
            inv = 1.0 / dist_sq
            if _det(rel_x, rel_y, w_x, w_y) > 0.0:
                dir_x = (rel_x * leg - rel_y * combined) * inv
                dir_y = (rel_x * combined + rel_y * leg) * inv
            else:
                dir_x = -(rel_x * leg + rel_y * combined) * inv
                dir_y = -(-rel_x * combined + rel_y * leg) * inv
            dot2 = rv_x * dir_x + rv_y * dir_y
            u_x, u_y = dot2 * dir_x - rv_x, dot2 * dir_y - rv_y
    else:  # overlapping: the cut-off circle of one period
        inv_dt = 1.0 / dt
        w_x, w_y = rv_x - inv_dt * rel_x, rv_y - inv_dt * rel_y
        w_len = math.sqrt(w_x * w_x + w_y * w_y)
        unit_x, unit_y = w_x / w_len, w_y / w_len
        dir_x, dir_y = unit_y, -unit_x
        scale = combined * inv_dt - w_len
        u_x, u_y = scale * unit_x, scale * unit_y
    lines[m, 0] = vx + 0.5 * u_x
    lines[m, 1] = vy + 0.5 * u_y
    lines[m, 2] = dir_x
    lines[m, 3] = dir_y


@jit_borrowing
def neighbours(
    px, py, active, n, i, robot_x, robot_y, visible, range_sq, max_neighbors, dist, index
):
    """RVO2's neighbour set of agent ``i``: the nearest ``max_neighbors`` within
    ``sqrt(range_sq)``, nearest first, into ``index`` (``n`` is the robot); the count."""
    count = 0
    if max_neighbors <= 0:
        return 0
    for j in range(n + 1):
        if j == i:
            continue
        if j < n:
            if not active[j]:
                continue
            qx, qy = px[j], py[j]
        else:
            if not visible:
                continue
            qx, qy = robot_x, robot_y
        d_sq = (px[i] - qx) * (px[i] - qx) + (py[i] - qy) * (py[i] - qy)
        if d_sq < range_sq:
            if count < max_neighbors:
                count += 1
            m = count - 1
            while m != 0 and d_sq < dist[m - 1]:
                dist[m] = dist[m - 1]
                index[m] = index[m - 1]
                m -= 1
            dist[m] = d_sq
            index[m] = j
            if count == max_neighbors:
                range_sq = dist[count - 1]
    return count


@jit
def crowdnav_preferred_velocity(x, y, goal_x, goal_y):
    """CrowdNav's preferred velocity (its ``policy/orca.py``): ``goal - position``, scaled
    to unit length only when longer than 1 m (a hard-coded 1 m/s, not the agent's
    preferred speed, which still caps the ORCA velocity)."""
    dx = goal_x - x
    dy = goal_y - y
    norm = math.sqrt(dx * dx + dy * dy)
    if norm > 1.0:
        return dx / norm, dy / norm
    return dx, dy
