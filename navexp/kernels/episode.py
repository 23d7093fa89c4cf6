"""The episode loop: all episodes of a batch in parallel (``prange`` over episodes).

Each sampling period ``dt``: the crowd model
places the obstacles at ``t = step * dt``; the true clearance
``d(t) = min_i (|x - c_i| - r_i)`` (and walls) and the crowd's own separation
(:mod:`navexp.kernels.separation`) are recorded; ``d(t) <= radius``
is a collision; the robot succeeds when it is within ``target_radius`` of the
target, or its last period's arc entered that circle; else the controller picks
``u``, a reactive crowd picks its velocities from the same instant (``react``),
the robot moves one exact Dubins arc and the crowd advances. An episode
ends at success, at a collision (when ``stop_on_collision``) or after
``max_steps`` periods (timeout). Metrics: time to goal, path length ``steps V dt``,
path efficiency (straight-line distance to the target circle / path length),
``min_t d(t)``, time with ``d(t) < d_safe``, mean ``|u|``.

One kernel is compiled per (controller, crowd model) by :func:`episode_kernel`:
the controller's and crowd model's kernels are globals of the compiled loop,
so nothing is dispatched per step, and numba caches each combination on disk.
"""

import functools
import math
import types

import numpy as np
from numba import prange

from navexp.kernels import contact
from navexp.kernels.binding import bind, unbound
from navexp.kernels.dubins import dubins_min_distance, dubins_step, first_entry
from navexp.kernels.jit import jit, jit_parallel
from navexp.kernels.records import (
    M_CONTACT_BEARING,
    M_CROWD_COLLISIONS,
    M_CROWD_MIN_SEPARATION,
    M_MEAN_ABS_TURN_RATE,
    M_MIN_CLEARANCE,
    M_OBSTACLE_CLOSING_SPEED,
    M_PATH_EFFICIENCY,
    M_PATH_LENGTH,
    M_ROBOT_CLOSING_SPEED,
    M_STEPS,
    M_TIME_TO_GOAL,
    M_UNSAFE_TIME,
    OUTCOME_COLLISION,
    OUTCOME_SUCCESS,
    OUTCOME_TIMEOUT,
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
    CrowdInputs,
)
from navexp.kernels.sensing import clearance
from navexp.kernels.separation import crowd_separation, group_leads

# the hooks the templates below call, bound per controller and crowd model (episode_kernel)
controller_workspace = controller_observe = controller_decide = unbound
crowd_start = crowd_place = crowd_react = crowd_advance = crowd_max_speed = unbound
crowd_separation_tracked = unbound  # a constant: does the crowd model track its separation
first_contact = attribute_contact = run_episode = unbound


def _run_episodes(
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
    """Template of the batch kernel: every episode in parallel (``run_episode`` is bound).

    Only arrays cross into the ``prange`` region (numba passes no tuples there):
    the records come as one-element arrays and the crowd as its arrays. ``abort``
    (one int64, set by another thread) ends every episode at its next period: the
    outputs are then incomplete and the caller discards them.
    """
    beam_cos = np.cos(offsets)  # once per batch: per episode it cost 12% of the speed
    beam_sin = np.sin(offsets)
    for e in prange(seeds.shape[0]):
        run_episode(
            e,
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


def _run_episode(
    e,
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
):
    """Template of one episode; ``controller_*`` and ``crowd_*`` are bound per kernel.

    A serial function of its own, so that numba's parallel transforms leave the
    step loop alone (inside the ``prange`` body it ran about 7% slower).
    """
    n_traced = trace_robot.shape[0]
    setup = setups[0]
    params = all_params[0]
    speed = setup.robot.speed
    radius = setup.robot.radius
    dt = setup.sim.dt
    max_steps = setup.sim.max_steps
    timeout_first = setup.sim.timeout_first
    stop = setup.sim.stop_on_collision
    target_r = setup.world.target_radius
    d_safe = params.d_safe
    crowd = CrowdInputs(
        anchors, discs, disc_group, walls, wall_discs, counts, track_x, track_y, t0, agents
    )
    seed = seeds[e]
    obs, state = crowd_start(crowd, setup, e, seed)
    ws = controller_workspace(params, setup, (offsets, beam_cos, beam_sin), obs)
    speed_cap = crowd_max_speed(state, obs)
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
    tracked = obs.count if crowd_separation_tracked else 0
    last_touch = np.full((tracked, tracked), -2, dtype=np.int32)
    order = np.arange(tracked)  # discs by x, kept across samples (crowd_separation)
    lead = group_leads(obs)
    crowd_min_sep = math.inf
    crowd_contacts = 0
    blame = (math.nan, math.nan, math.nan)  # the first collision's attribution
    for step in range(max_steps + 1):
        if abort[0] != 0:  # the caller was interrupted: these outputs are discarded
            break
        t = step * dt
        crowd_place(state, obs, t)
        d = clearance(x, y, obs.x, obs.y, obs.radius, obs.count, obs.walls, obs.n_walls)
        if crowd_separation_tracked:  # a constant of the crowd model
            sep, begun = crowd_separation(obs, last_touch, step, order, lead)
            crowd_min_sep = min(crowd_min_sep, sep)
            crowd_contacts += begun
        if e < n_traced:
            trace_robot[e, step, T_X] = x
            trace_robot[e, step, T_Y] = y
            trace_robot[e, step, T_THETA] = theta
            trace_robot[e, step, T_CLEARANCE] = d
            for i in range(obs.count):
                present = obs.radius[i] > 0.0
                trace_obstacles[e, step, i, 0] = obs.x[i] if present else math.nan
                trace_obstacles[e, step, i, 1] = obs.y[i] if present else math.nan
                trace_obstacles[e, step, i, 2] = obs.vx[i] if present else math.nan
                trace_obstacles[e, step, i, 3] = obs.vy[i] if present else math.nan
        if timeout_first and step == max_steps:  # CrowdNav's: the limit comes first
            break
        if reached:  # the last period's arc entered the target before touching anything
            result = OUTCOME_SUCCESS
            break
        min_clear = min(min_clear, d)
        if d <= radius:
            if not collided:
                blame = contact.attribute_sample(obs, x, y, theta, speed, radius)
            collided = True
            if stop:
                break
        if math.hypot(tx - x, ty - y) <= target_r:
            result = OUTCOME_SUCCESS
            break
        if step == max_steps:
            break
        if d < d_safe:
            unsafe += 1
        controller_observe(params, setup, x, y, theta, obs, seed, step, ws)
        u = controller_decide(params, setup, x, y, theta, tx, ty, seed, step, ws)
        crowd_react(state, obs, setup, x, y, theta)
        if e < n_traced:
            trace_robot[e, step, T_U] = u
        sum_abs_u += abs(u)
        steps += 1
        x1, y1, theta1 = dubins_step(x, y, theta, u, speed, dt)
        if timeout_first and step == max_steps - 1:  # this period ends in the timeout
            x, y, theta = x1, y1, theta1
            crowd_advance(state, dt)
            continue
        reached = dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, tx, ty) <= target_r
        touch, touch_clear, hit = first_contact(
            state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap
        )
        if touch <= dt and (
            not reached or touch < first_entry(x, y, theta, u, speed, dt, tx, ty, target_r)
        ):
            if not collided:
                blame = attribute_contact(state, obs, hit, x, y, theta, u, speed, t, touch)
            collided = True  # touched an obstacle between samples, before any target entry
            reached = False
            min_clear = min(min_clear, touch_clear)
            if stop:
                break
        x, y, theta = x1, y1, theta1
        crowd_advance(state, dt)
    if collided:
        result = OUTCOME_COLLISION
    outcome[e] = result
    path = steps * speed * dt
    metrics[e, M_STEPS] = steps
    metrics[e, M_PATH_LENGTH] = path
    metrics[e, M_MIN_CLEARANCE] = min_clear
    metrics[e, M_UNSAFE_TIME] = unsafe * dt
    metrics[e, M_MEAN_ABS_TURN_RATE] = sum_abs_u / steps if steps > 0 else 0.0
    metrics[e, M_CROWD_MIN_SEPARATION] = crowd_min_sep if crowd_min_sep < math.inf else math.nan
    metrics[e, M_CROWD_COLLISIONS] = crowd_contacts if crowd_separation_tracked else math.nan
    metrics[e, M_CONTACT_BEARING] = blame[0] if collided else math.nan
    metrics[e, M_OBSTACLE_CLOSING_SPEED] = blame[1] if collided else math.nan
    metrics[e, M_ROBOT_CLOSING_SPEED] = blame[2] if collided else math.nan
    if result == OUTCOME_SUCCESS:
        metrics[e, M_TIME_TO_GOAL] = steps * dt
        straight = math.hypot(tx - poses[e, S_X], ty - poses[e, S_Y]) - target_r
        metrics[e, M_PATH_EFFICIENCY] = straight / path if path > 0.0 else 1.0
    else:
        metrics[e, M_TIME_TO_GOAL] = math.nan
        metrics[e, M_PATH_EFFICIENCY] = math.nan


@functools.cache
def episode_kernel(controller: types.ModuleType, crowd_model: types.ModuleType):
    """The compiled batch kernel for one controller and crowd model.

    Parameters
    ----------
    controller : module
        A controller kernel module (:data:`navexp.contracts.CONTROLLER`).
    crowd_model : module
        A crowd-model kernel module (:data:`navexp.contracts.CROWD_MODEL`).

    Returns
    -------
    callable
        ``kernel(setup, params, offsets, *crowd, poses, seeds, outcome, metrics,
        trace_robot, trace_obstacles, abort)``: a one-element
        :data:`~navexp.kernels.records.SETUP` array, a one-element array of the
        controller's ``PARAMS``, the beam offsets (K,), the fields of
        :class:`~navexp.kernels.records.CrowdInputs` in order, poses (E, N_POSE),
        seeds (E,) uint64; outputs outcome (E,) int64, metrics (E, N_METRICS),
        traces (E_traced, steps + 1, N_TRACE) and (E_traced, steps + 1, D, 4) (disc ``x, y, vx,
        vy``); ``abort`` (1,) int64, nonzero to end every episode at its next period.
    """
    short = [m.__name__.rsplit(".", 1)[-1] for m in (controller, crowd_model)]
    name = f"run_episodes_{short[0]}_{short[1]}"
    first_contact, attribute_contact = contact_kernels(crowd_model)
    bound = dict(
        _run_episodes.__globals__,
        first_contact=first_contact,
        attribute_contact=attribute_contact,
        controller_workspace=controller.workspace,
        controller_observe=controller.observe,
        controller_decide=controller.decide,
        crowd_start=crowd_model.start,
        crowd_place=crowd_model.place,
        crowd_advance=crowd_model.advance,
        crowd_react=crowd_model.react,
        crowd_separation_tracked=crowd_model.SEPARATION_TRACKED,
        crowd_max_speed=crowd_model.max_speed,
    )
    episode = jit(bind(_run_episode, bound, f"{name}_one"))
    return jit_parallel(bind(_run_episodes, dict(bound, run_episode=episode), name))


@functools.cache
def contact_kernels(crowd_model: types.ModuleType):
    """The exact-contact templates of :mod:`navexp.kernels.contact` bound to a crowd
    model's ``disc_at`` and ``speed_bound``: ``(first_contact, attribute_contact)``."""
    short = crowd_model.__name__.rsplit(".", 1)[-1]
    touching = dict(
        vars(contact), crowd_disc_at=crowd_model.disc_at, crowd_speed_bound=crowd_model.speed_bound
    )
    for template in (
        contact._gap,
        contact._contact_with,
        contact._first_contact,
        contact._attribute_contact,
    ):
        touching[template.__name__] = jit(bind(template, touching, f"{template.__name__}_{short}"))
    return touching["_first_contact"], touching["_attribute_contact"]
