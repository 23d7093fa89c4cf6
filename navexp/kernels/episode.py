"""The episode loop: all episodes of a batch in parallel (``prange`` over episodes).

One kernel is compiled per (controller, motion model) by :func:`episode_kernel`;
the choice is a compile-time constant, so nothing is dispatched per step. Each
episode runs until success, collision (when ``stop_on_collision``) or
``max_steps`` periods, and writes its outcome and metrics (ALGORITHM.md section 6).
"""

import functools
import math

import numpy as np
from numba import prange

from navexp.kernels.dubins import dubins_min_distance, dubins_step
from navexp.kernels.integrated import integrated_control
from navexp.kernels.jit import jit_parallel
from navexp.kernels.motion import advance_anchors, place_members, replay_tracks
from navexp.kernels.params import (
    A_VX,
    A_VY,
    A_X,
    A_Y,
    C_ANCHORS,
    C_DISCS,
    C_WALL_DISCS,
    C_WALLS,
    CONTROLLER_INTEGRATED,
    CONTROLLER_VO,
    D_AMP,
    D_FREQ,
    D_OFF_X,
    D_OFF_Y,
    D_PHASE,
    D_RADIUS,
    M_MEAN_ABS_TURN_RATE,
    M_MIN_CLEARANCE,
    M_PATH_EFFICIENCY,
    M_PATH_LENGTH,
    M_STEPS,
    M_TIME_TO_GOAL,
    M_UNSAFE_TIME,
    MOTION_LINEAR,
    MOTION_REPLAY,
    OUTCOME_COLLISION,
    OUTCOME_SUCCESS,
    OUTCOME_TIMEOUT,
    P_CANDIDATES,
    P_D_SAFE,
    P_DROPOUT,
    P_DT,
    P_FOV,
    P_FRAME_DT,
    P_MAX_STEPS,
    P_NOISE_STD,
    P_RADIUS,
    P_RANGE,
    P_SPEED,
    P_STOP_ON_COLLISION,
    P_TARGET_RADIUS,
    P_VO_SHAPE,
    P_WALL_DISC_RADIUS,
    P_X_MAX,
    P_X_MIN,
    P_Y_MAX,
    P_Y_MIN,
    S_TARGET_X,
    S_TARGET_Y,
    S_THETA,
    S_X,
    S_Y,
    T_CLEARANCE,
    T_THETA,
    T_U,
    T_X,
    T_Y,
)
from navexp.kernels.sensing import clearance, corrupt_scan, scan_exact
from navexp.kernels.velocity_obstacle import vo_control, vo_obstacles

CONTROLLER_IDS = {"integrated": CONTROLLER_INTEGRATED, "vo": CONTROLLER_VO}
MOTION_IDS = {"linear": MOTION_LINEAR, "replay": MOTION_REPLAY}


@functools.cache
def episode_kernel(controller, motion):
    """The compiled batch kernel for one controller and motion model.

    Parameters
    ----------
    controller : {"integrated", "vo"}
    motion : {"linear", "replay"}

    Returns
    -------
    callable
        ``kernel(params, offsets, seeds, poses, counts, anchors, discs, disc_group,
        walls, wall_discs, track_x, track_y, t0, outcome, metrics, trace_robot,
        trace_obstacles)``; see :func:`navexp.batch.run_chunk` for the shapes.
    """
    ctrl = CONTROLLER_IDS[controller]
    mot = MOTION_IDS[motion]

    def run_episodes(params, offsets, seeds, poses, counts, anchors, discs, disc_group, walls,
                     wall_discs, track_x, track_y, t0, outcome, metrics, trace_robot,
                     trace_obstacles):  # fmt: skip
        n_episodes = seeds.shape[0]
        beams = offsets.shape[0]
        max_discs = discs.shape[1]
        n_traced = trace_robot.shape[0]
        max_steps = int(params[P_MAX_STEPS])
        speed = params[P_SPEED]
        dt = params[P_DT]
        radius = params[P_RADIUS]
        d_safe = params[P_D_SAFE]
        target_r = params[P_TARGET_RADIUS]
        stop = params[P_STOP_ON_COLLISION] > 0.0
        beam_cos = np.cos(offsets)
        beam_sin = np.sin(offsets)
        for e in prange(n_episodes):
            seed = seeds[e]
            ranges = np.empty(beams)
            diff = np.zeros(beams + 1, dtype=np.int64)
            blocked = np.zeros(beams, dtype=np.bool_)
            ox = np.empty(max_discs)
            oy = np.empty(max_discs)
            ovx = np.empty(max_discs)
            ovy = np.empty(max_discs)
            orad = np.zeros(max_discs)
            ax = anchors[e, :, A_X].copy()
            ay = anchors[e, :, A_Y].copy()
            avx = anchors[e, :, A_VX].copy()
            avy = anchors[e, :, A_VY].copy()
            vo_discs = np.empty((max_discs + wall_discs.shape[1], 5))
            vo_work = np.empty_like(vo_discs)
            cand_d = np.empty(max(int(params[P_CANDIDATES]), 1))
            cand_done = np.empty(cand_d.shape[0], dtype=np.bool_)
            n_anchors = counts[e, C_ANCHORS]
            n_discs = counts[e, C_DISCS]
            n_walls = counts[e, C_WALLS]
            n_wall_discs = counts[e, C_WALL_DISCS]
            x = poses[e, S_X]
            y = poses[e, S_Y]
            theta = poses[e, S_THETA]
            tx = poses[e, S_TARGET_X]
            ty = poses[e, S_TARGET_Y]
            result = OUTCOME_TIMEOUT
            collided = False
            min_clear = math.inf
            unsafe = 0
            sum_abs_u = 0.0
            steps = 0
            reached = False  # the last period's path entered the target
            for step in range(max_steps + 1):
                t = step * dt
                if mot == MOTION_LINEAR:
                    place_members(t, ax, ay, avx, avy, disc_group[e], discs[e, :, D_OFF_X],
                                  discs[e, :, D_OFF_Y], discs[e, :, D_AMP], discs[e, :, D_FREQ],
                                  discs[e, :, D_PHASE], discs[e, :, D_RADIUS], n_discs,
                                  ox, oy, ovx, ovy, orad)  # fmt: skip
                else:
                    replay_tracks(t0[e] + t, params[P_FRAME_DT], track_x, track_y, disc_group[e],
                                  n_discs, discs[e, 0, D_RADIUS], ox, oy, ovx, ovy, orad)  # fmt: skip
                d = clearance(x, y, ox, oy, orad, n_discs, walls[e], n_walls)
                min_clear = min(min_clear, d)
                if e < n_traced:
                    trace_robot[e, step, T_X] = x
                    trace_robot[e, step, T_Y] = y
                    trace_robot[e, step, T_THETA] = theta
                    trace_robot[e, step, T_CLEARANCE] = d
                    for i in range(n_discs):
                        trace_obstacles[e, step, i, 0] = ox[i] if orad[i] > 0.0 else math.nan
                        trace_obstacles[e, step, i, 1] = oy[i] if orad[i] > 0.0 else math.nan
                if d <= radius:
                    collided = True
                    if stop:
                        break
                if reached or math.hypot(tx - x, ty - y) <= target_r:
                    result = OUTCOME_SUCCESS
                    break
                if step == max_steps:
                    break
                if d < d_safe:
                    unsafe += 1
                if ctrl == CONTROLLER_INTEGRATED:
                    scan_exact(x, y, theta, beam_cos, beam_sin, params[P_FOV], params[P_RANGE], ox,
                               oy, orad, n_discs, walls[e], n_walls, ranges)  # fmt: skip
                    corrupt_scan(ranges, params[P_RANGE], params[P_NOISE_STD], params[P_DROPOUT],
                                 seed, step)  # fmt: skip
                    u = integrated_control(x, y, theta, tx, ty, ranges, offsets, beam_cos,
                                           beam_sin, params, diff, blocked)  # fmt: skip
                else:
                    n_vo = vo_obstacles(ox, oy, ovx, ovy, orad, disc_group[e], n_discs, avx, avy,
                                        wall_discs[e], n_wall_discs, params[P_VO_SHAPE],
                                        params[P_WALL_DISC_RADIUS],
                                        vo_discs)  # fmt: skip
                    u = vo_control(x, y, theta, tx, ty, vo_discs, n_vo, params, seed, step, vo_work,
                                   cand_d, cand_done)  # fmt: skip
                if e < n_traced:
                    trace_robot[e, step, T_U] = u
                sum_abs_u += abs(u)
                steps += 1
                x1, y1, theta1 = dubins_step(x, y, theta, u, speed, dt)
                reached = dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, tx, ty) <= target_r
                x, y, theta = x1, y1, theta1
                if mot == MOTION_LINEAR:
                    advance_anchors(ax, ay, avx, avy, n_anchors, dt, params[P_X_MIN],
                                    params[P_X_MAX], params[P_Y_MIN], params[P_Y_MAX])  # fmt: skip
            if collided:
                result = OUTCOME_COLLISION
            outcome[e] = result
            path = steps * speed * dt
            metrics[e, M_STEPS] = steps
            metrics[e, M_PATH_LENGTH] = path
            metrics[e, M_MIN_CLEARANCE] = min_clear
            metrics[e, M_UNSAFE_TIME] = unsafe * dt
            metrics[e, M_MEAN_ABS_TURN_RATE] = sum_abs_u / steps if steps > 0 else 0.0
            if result == OUTCOME_SUCCESS:
                metrics[e, M_TIME_TO_GOAL] = steps * dt
                straight = math.hypot(tx - poses[e, S_X], ty - poses[e, S_Y]) - target_r
                metrics[e, M_PATH_EFFICIENCY] = straight / path if path > 0.0 else 1.0
            else:
                metrics[e, M_TIME_TO_GOAL] = math.nan
                metrics[e, M_PATH_EFFICIENCY] = math.nan

    run_episodes.__name__ = run_episodes.__qualname__ = f"run_episodes_{controller}_{motion}"
    return jit_parallel(run_episodes)
