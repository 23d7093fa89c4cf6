"""The integrated-representation controller (Savkin & Wang 2014; ALGORITHM.md section 4).

From the current scan only: every return point blocks an interval of headings
whose look-ahead segment would pass within ``d_safe`` of it; the union of the
intervals (a difference array over the heading grid) is the blocked set. The
robot heads for the target when its direction is free, else for the free
heading nearest to it, with a saturated proportional turn law.
"""

import math

from navexp.kernels.geometry import wrap_angle
from navexp.kernels.jit import jit
from navexp.kernels.params import (
    FALLBACK_TURN,
    P_D_SAFE,
    P_DT,
    P_FALLBACK,
    P_FOV,
    P_GAIN,
    P_LOOK_AHEAD,
    P_MAX_TURN_RATE,
    P_ORBIT_ESCAPE,
    P_RANGE,
    P_SPEED,
    P_TARGET_RADIUS,
)

TIE_EPS = 1e-9  # rad: headings this close in distance to the target count as tied
GRID_EPS = 1e-9  # in grid steps: a half-width this close to a whole number of steps is one


@jit
def blocked_half_width(rho, look_ahead, d_safe):
    """Half-width (rad) of the heading interval a return point at range ``rho`` blocks.

    Zero when the point blocks nothing (it is at ``look_ahead + d_safe`` or beyond).
    """
    if rho <= d_safe:
        return 0.5 * math.pi
    if rho * rho <= look_ahead * look_ahead + d_safe * d_safe:
        return math.asin(d_safe / rho)
    if rho < look_ahead + d_safe:
        c = (rho * rho + look_ahead * look_ahead - d_safe * d_safe) / (2.0 * rho * look_ahead)
        return math.acos(min(1.0, c))
    return 0.0


@jit
def blocked_headings(ranges, max_range, fov, look_ahead, d_safe, diff, blocked):
    """Mark the blocked headings of the grid (one heading per beam) in ``blocked``.

    Parameters
    ----------
    ranges : ndarray, shape (K,)
        Scan, m; ``max_range`` means no return.
    max_range, fov, look_ahead, d_safe : float
        R_s (m), field of view (rad), C (m), d_safe (m).
    diff : ndarray of int64, shape (K + 1,)
        Scratch for the difference array.
    blocked : ndarray of bool, shape (K,)
        Output: heading ``k`` (offset of beam ``k``) is blocked.
    """
    beams = ranges.shape[0]
    step = fov / beams
    full_circle = fov >= 2.0 * math.pi - 1e-12
    diff[:] = 0
    for k in range(beams):
        if ranges[k] >= max_range:
            continue
        half = blocked_half_width(ranges[k], look_ahead, d_safe)
        if half <= 0.0:
            continue
        # |j - k| * step < half  <=>  |j - k| <= m (exact multiples of step are not inside)
        m = int(math.ceil(half / step - GRID_EPS)) - 1
        lo = k - m
        hi = k + m
        if full_circle:
            if 2 * m + 1 >= beams:
                diff[0] += 1
                diff[beams] -= 1
            elif lo < 0:
                diff[lo + beams] += 1
                diff[beams] -= 1
                diff[0] += 1
                diff[hi + 1] -= 1
            elif hi >= beams:
                diff[lo] += 1
                diff[beams] -= 1
                diff[0] += 1
                diff[hi - beams + 1] -= 1
            else:
                diff[lo] += 1
                diff[hi + 1] -= 1
        else:
            diff[max(lo, 0)] += 1
            diff[min(hi, beams - 1) + 1] -= 1
    count = 0
    for k in range(beams):
        count += diff[k]
        blocked[k] = count > 0


@jit
def heading_is_free(rel, length, ranges, beam_cos, beam_sin, max_range, d_safe):
    """Whether the heading ``rel`` (rad, relative to the robot's heading) is clear for a
    look-ahead segment of ``length`` m: no return point within ``d_safe`` of the segment,
    and none within ``d_safe`` of the robot less than 90 degrees off it."""
    hx = math.cos(rel)
    hy = math.sin(rel)
    d2 = d_safe * d_safe
    for k in range(ranges.shape[0]):
        rho = ranges[k]
        if rho >= max_range or rho >= length + d_safe:
            continue
        s = rho * (beam_cos[k] * hx + beam_sin[k] * hy)  # return point along the heading
        if rho <= d_safe:
            if s > 0.0:
                return False
        elif s > 0.0:
            if s <= length:
                if rho * rho - s * s < d2:
                    return False
            elif rho * rho + length * length - 2.0 * s * length < d2:
                return False
    return True


@jit
def choose_free_heading(target_rel, offsets, blocked):
    """Index of the free grid heading nearest to ``target_rel``; -1 if none is free.

    Ties go to the heading nearer the current one, then to the left (larger angle).
    """
    best = -1
    best_d = math.inf
    best_turn = math.inf
    best_side = -math.inf
    for k in range(offsets.shape[0]):
        if blocked[k]:
            continue
        signed = wrap_angle(offsets[k] - target_rel)
        d = abs(signed)
        turn = abs(offsets[k])
        if d < best_d - TIE_EPS:
            better = True
        elif d <= best_d + TIE_EPS:
            if turn < best_turn - TIE_EPS:
                better = True
            elif turn <= best_turn + TIE_EPS:
                better = signed > best_side
            else:
                better = False
        else:
            better = False
        if better:
            best, best_d, best_turn, best_side = k, d, turn, signed
    return best


@jit
def target_inside_turn(x, y, theta, target_x, target_y, turn_sign, turn_radius, target_radius):
    """Whether turning at full rate toward ``turn_sign`` circles without entering the target.

    The full-rate circle has centre ``c`` at ``turn_radius`` to that side; the robot
    on it enters the target only if ``|target - c| >= turn_radius - target_radius``.
    """
    cx = x - turn_sign * turn_radius * math.sin(theta)
    cy = y + turn_sign * turn_radius * math.cos(theta)
    return math.hypot(target_x - cx, target_y - cy) < turn_radius - target_radius


@jit
def integrated_control(x, y, theta, target_x, target_y, ranges, offsets, beam_cos, beam_sin, params,
                       diff, blocked):  # fmt: skip
    """Turn rate u (rad/s) of the integrated-representation controller.

    Parameters
    ----------
    x, y, theta : float
        Robot pose (m, m, rad).
    target_x, target_y : float
        Target centre, m.
    ranges, offsets : ndarray, shape (K,)
        Scan (m) and beam offsets relative to the heading (rad).
    beam_cos, beam_sin : ndarray, shape (K,)
        Cosine and sine of the offsets.
    params : ndarray
        Parameter vector (:mod:`navexp.kernels.params`).
    diff, blocked : ndarray
        Scratch of shapes (K + 1,) int64 and (K,) bool.
    """
    max_range = params[P_RANGE]
    fov = params[P_FOV]
    look_ahead = params[P_LOOK_AHEAD]
    d_safe = params[P_D_SAFE]
    u_max = params[P_MAX_TURN_RATE]
    dist = math.hypot(target_x - x, target_y - y)
    target_rel = wrap_angle(math.atan2(target_y - y, target_x - x) - theta)
    in_view = abs(target_rel) <= 0.5 * fov
    length = min(look_ahead, dist)
    if in_view and heading_is_free(
        target_rel, length, ranges, beam_cos, beam_sin, max_range, d_safe
    ):
        desired_rel = target_rel
    else:
        blocked_headings(ranges, max_range, fov, look_ahead, d_safe, diff, blocked)
        k = choose_free_heading(target_rel, offsets, blocked)
        if k >= 0:
            desired_rel = offsets[k]
        elif params[P_FALLBACK] == FALLBACK_TURN:
            left = 0.0
            n_left = 0
            right = 0.0
            n_right = 0
            for j in range(offsets.shape[0]):
                if offsets[j] > 0.0:
                    left += ranges[j]
                    n_left += 1
                elif offsets[j] < 0.0:
                    right += ranges[j]
                    n_right += 1
            mean_left = left / max(n_left, 1)
            mean_right = right / max(n_right, 1)
            return u_max if mean_left >= mean_right else -u_max
        else:
            best = 0
            for j in range(ranges.shape[0]):
                if ranges[j] > ranges[best]:
                    best = j
            desired_rel = offsets[best]
    gain = params[P_GAIN]
    if gain <= 0.0:
        gain = 1.0 / params[P_DT]
    u = min(max(gain * wrap_angle(desired_rel), -u_max), u_max)
    if (
        params[P_ORBIT_ESCAPE] > 0.0
        and desired_rel == target_rel
        and abs(u) == u_max
        and target_inside_turn(x, y, theta, target_x, target_y, math.copysign(1.0, u),
                               params[P_SPEED] / u_max, params[P_TARGET_RADIUS])
    ):  # fmt: skip
        return 0.0  # the target is inside the turning circle: straighten out to reach it
    return u
