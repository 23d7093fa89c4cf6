"""One episode, period by period (the batch loop,
:func:`navexp.kernels.parallel_loop.run_episodes`, runs every episode of a chunk in
parallel).

Each sampling period ``dt``: the crowd model places the obstacles at ``t = step *
dt``; the true clearance ``d(t) = min_i (|x - c_i| - r_i)`` (and walls) and the
crowd's own separation (:mod:`navexp.kernels.separation`) are recorded; ``d(t) <=
radius`` is a collision; the robot succeeds when it is within ``target_radius`` of
the target, or its last period's path entered that circle; else the controller
picks its action, the robot model turns it into the period's motion (an exact arc
or a straight segment, :data:`navexp.contracts.ROBOT_MODEL`), a reactive crowd
picks its velocities from the same instant (``react``, seeing the robot's velocity
by ``scenario.robot_velocity_rule``), the robot moves and the crowd advances. With
``sim.collision_rule=crowdnav`` contacts and arrivals are CrowdNav's instead
(:data:`navexp.config.groups.COLLISION_RULES`). An episode ends at success, at a
collision (when ``stop_on_collision``) or after ``max_steps`` periods (timeout).
Metrics: time to goal, path length (``steps V dt``, or the sum of the robot's
speeds times ``dt`` for a robot of varying speed), path efficiency (straight-line
distance to the target circle / path length), ``min_t d(t)``, time with ``d(t) <
d_safe``, mean ``|u|`` (NaN for a robot without a turn rate).

One episode function is compiled per (controller, crowd model, robot model) by
:func:`episode_kernel`: their kernels are globals of it, so nothing is dispatched
per step, and numba caches each combination on disk.
"""

import functools
import math
import types

import numpy as np

from navexp.config.groups import COLLISION_RULES
from navexp.config.scenarios import ROBOT_VELOCITY_RULES
from navexp.kernels import contact, stage_twice
from navexp.kernels.binding import bind, unbound
from navexp.kernels.contact import crowdnav_contact
from navexp.kernels.dubins import dubins_step, first_entry, heading_velocity, path_enters
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.parallel_loop import EpisodeLoop, episode_types, run_episodes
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
from navexp.kernels.sensing import clearance_and_near
from navexp.kernels.separation import crowd_separation, group_leads

COLLISION_CROWDNAV = COLLISION_RULES.index("crowdnav")
ROBOT_VELOCITY_LAST_PERIOD = ROBOT_VELOCITY_RULES.index("last_period")

# the hooks the templates below call, bound per controller and crowd model (episode_kernel)
controller_workspace = controller_observe = controller_decide = unbound
robot_start_speed = robot_motion = unbound
robot_constant_speed = unbound  # a constant: path length = periods x speed x dt
crowd_start = crowd_place = crowd_react = crowd_advance = crowd_max_speed = unbound
crowd_separation_tracked = unbound  # a constant: does the crowd model track its separation
first_contact = attribute_contact = unbound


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
    radius = setup.robot.radius
    dt = setup.sim.dt
    max_steps = setup.sim.max_steps
    crowdnav_contacts = setup.sim.collision_rule == COLLISION_CROWDNAV
    seen_last_period = setup.crowd.robot_velocity_rule == ROBOT_VELOCITY_LAST_PERIOD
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
    near_reach = (setup.robot.speed + speed_cap) * dt  # the contact search's reach at V
    near = np.empty(obs.count, dtype=np.int64)  # the discs within it, at each sample
    x = poses[e, S_X]
    y = poses[e, S_Y]
    theta = poses[e, S_THETA]
    moving = robot_start_speed(setup)  # the robot's speed now, m/s
    x_before, y_before = x, y  # the robot one sample earlier (still at the start)
    travelled = 0.0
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
        d, n_near = clearance_and_near(x, y, obs, near_reach, radius, near)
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
        if reached:  # the last period's arc entered the target before touching anything
            result = OUTCOME_SUCCESS
            break
        min_clear = min(min_clear, d)
        if d <= radius and not crowdnav_contacts:  # CrowdNav's finds it in the next period
            if not collided:
                blame = contact.attribute_sample(obs, x, y, theta, moving, radius)
            collided = True
            if stop:
                break
        to_target = math.hypot(tx - x, ty - y)
        if to_target <= target_r:
            result = OUTCOME_SUCCESS
            break
        if step == max_steps:
            break
        if d < d_safe:
            unsafe += 1
        controller_observe(params, setup, x, y, theta, obs, seed, step, ws)
        action = controller_decide(params, setup, x, y, theta, tx, ty, seed, step, ws)
        heading, speed, u = robot_motion(setup, theta, moving, action)
        if seen_last_period:  # CrowdNav's: the velocity of the period that just ended
            robot_vx, robot_vy = (x - x_before) / dt, (y - y_before) / dt
        else:
            robot_vx, robot_vy = heading_velocity(moving, theta)
        crowd_react(state, obs, setup, x, y, robot_vx, robot_vy)
        if e < n_traced:
            trace_robot[e, step, T_U] = u
        sum_abs_u += abs(u)
        steps += 1
        travelled += speed
        x1, y1, theta1 = dubins_step(x, y, heading, u, speed, dt)
        if crowdnav_contacts:  # the end point alone counts for the target (next sample)
            hit = crowdnav_contact(obs, x, y, x1, y1, radius, dt)
            if hit >= 0:
                if not collided:
                    blame = contact.closing(
                        x, y, heading, speed, obs.x[hit], obs.y[hit], obs.vx[hit], obs.vy[hit]
                    )
                collided = True
                if stop:
                    break
        else:
            reached = path_enters(x, y, heading, u, speed, dt, x1, y1, tx, ty, target_r, to_target)
            touch, touch_clear, hit = first_contact(
                state,
                obs,
                x,
                y,
                heading,
                u,
                speed,
                radius,
                t,
                dt,
                speed_cap,
                (near_reach, n_near, near),
            )
            if touch <= dt and (
                not reached or touch < first_entry(x, y, heading, u, speed, dt, tx, ty, target_r)
            ):
                if not collided:
                    blame = attribute_contact(state, obs, hit, x, y, heading, u, speed, t, touch)
                collided = True  # touched an obstacle between samples, before any target entry
                reached = False
                min_clear = min(min_clear, touch_clear)
                if stop:
                    break
        x_before, y_before, x, y, theta = x, y, x1, y1, theta1
        moving = speed
        crowd_advance(state, dt)
    if collided:
        result = OUTCOME_COLLISION
    outcome[e] = result
    path = steps * setup.robot.speed * dt if robot_constant_speed else travelled * dt
    metrics[e, M_STEPS] = steps
    metrics[e, M_PATH_LENGTH] = path
    metrics[e, M_MIN_CLEARANCE] = min_clear
    metrics[e, M_UNSAFE_TIME] = unsafe * dt
    turns = robot_constant_speed  # a turn-rate robot (a holonomic one has no turn rate)
    metrics[e, M_MEAN_ABS_TURN_RATE] = (
        (sum_abs_u / steps if steps > 0 else 0.0) if turns else math.nan
    )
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
def episode_kernel(
    controller: types.ModuleType,
    crowd_model: types.ModuleType,
    robot_model: types.ModuleType,
    twice: str | None = None,
):
    """The batch kernel for one controller, crowd model and robot model: the batch loop
    bound to their compiled episode function (:class:`~navexp.kernels.parallel_loop.EpisodeLoop`).

    Parameters
    ----------
    controller : module
        A controller kernel module (:data:`navexp.contracts.CONTROLLER`).
    crowd_model : module
        A crowd-model kernel module (:data:`navexp.contracts.CROWD_MODEL`).
    robot_model : module
        A robot-model kernel module (:data:`navexp.contracts.ROBOT_MODEL`).
    twice : str, optional
        A stage of :data:`navexp.kernels.stage_twice.STAGES` to run twice per period:
        the benchmark's variant for timing that stage (the rows are the same).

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
    short = [m.__name__.rsplit(".", 1)[-1] for m in (controller, crowd_model, robot_model)]
    name = f"run_episodes_{short[0]}_{short[1]}_{short[2]}" + (f"_x2_{twice}" if twice else "")
    first_contact, attribute_contact = contact_kernels(crowd_model)
    bound = dict(
        _run_episode.__globals__,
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
        robot_start_speed=robot_model.start_speed,
        robot_motion=robot_model.motion,
        robot_constant_speed=robot_model.CONSTANT_SPEED,
    )
    if twice is not None:
        hook = stage_twice.HOOKS[twice]
        template = stage_twice.TEMPLATES[twice]
        doubled = bind(template, dict(vars(stage_twice), stage_hook=bound[hook]), f"{name}_{hook}")
        bound[hook] = jit_borrowing(doubled)
    episode = jit(bind(_run_episode, bound, f"{name}_one"), by_address=True)
    return EpisodeLoop(run_episodes, episode, episode_types)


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
        touching[template.__name__] = jit_borrowing(
            bind(template, touching, f"{template.__name__}_{short}")
        )
    return touching["_first_contact"], touching["_attribute_contact"]
