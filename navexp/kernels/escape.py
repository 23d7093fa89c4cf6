"""Escape search: could any admissible control have kept the robot clear of every obstacle?

A robot state is an *inevitable collision state* (ICS; Fraichard & Asama,
"Inevitable collision states: a step towards safer robots?", Advanced Robotics
18(10), 2004) when every admissible future of the robot collides. Here the
futures are searched in hindsight, with the obstacles' actual motion (the crowd
model replayed from the episode's seed; only crowds that do not react to the
robot, so that the robot's choice cannot change them), over a finite horizon:
from state ``(x, y, theta)`` at step ``k0``, is there a sequence of turn rates,
one per period, from ``controls * U_max``, that touches nothing (exact contacts,
:mod:`navexp.kernels.contact`) until step ``k_end``, or enters the target first?

The search is breadth-first over periods, the frontier being real states reached
by real control sequences. States that fall in the same cell of
``cell_xy`` x ``cell_xy`` x ``cell_theta`` are merged (one representative kept);
when more than ``max_frontier`` cells survive, the cells are doubled until they
fit. So an escape found is an escape (its trajectory was checked exactly), while
"none found" holds up to the merging and the finite control set: the tests and
docs/findings.md measure how often a finer search changes the answer.

Among static obstacles (the episode's speed bound is 0) an escape is certified
early: a state whose full turning circle (left or right, radius ``V / U_max``)
touches nothing can circle for ever (:func:`circle_clear`, exact).

``escape_kernel(crowd_model)`` binds the crowd model and its exact-contact kernels
(:func:`navexp.kernels.episode.contact_kernels`, the episode loop's own). It is not part
of the episode loop: no row depends on it (no part's fingerprint covers it: :mod:`navexp.study.fingerprint`).
"""

import functools
import types

import numpy as np

from navexp.kernels.binding import bind, unbound
from navexp.kernels.contact import every_disc
from navexp.kernels.dubins import dubins_step, first_entry, heading_velocity
from navexp.kernels.episode import contact_kernels
from navexp.kernels.escape_geometry import (
    cell_keys,
    circling_clear,
    clear_at,
    merge_cells,
    nearest_obstacle,
    surface_distance,
)
from navexp.kernels.jit import jit
from navexp.kernels.parallel_loop import EpisodeLoop, search_episode_types, search_episodes
from navexp.kernels.records import S_TARGET_X, S_TARGET_Y, T_THETA, T_U, T_X, T_Y, CrowdInputs

# columns of the search's output (E, N_ESCAPE)
X_ESCAPED = 0  # 1: an escape exists from the reference state; 0: none found
X_HIT = 1  # index of the obstacle touched in the episode (discs, then walls); -1: none
X_SENSED = 2  # first step at which that obstacle was within the scanner's range
X_REFERENCE = 3  # the step searched from: max(sensed, contact step - lookback)
X_END = 4  # the step an escape must reach (contact step + horizon, at most max_steps)
X_PEAK = 5  # largest frontier (states) the search held
X_COARSENED = 6  # times the cells were doubled to fit max_frontier
X_CONTACT = 7  # the step whose period holds the contact (or whose sample overlaps)
X_NO_RETURN = 8  # first step of the robot's trajectory with no escape (contact step + 1: none)
N_ESCAPE = 9

FATE_MOVED, FATE_CONTACT, FATE_TARGET = 0, 1, 2  # what one period does to a searched state
PROBE_SWITCHES = np.array([1, 3, 6, 10, 15, 1_000_000])  # periods before a probe's second control


# the hooks the templates below call, bound per crowd model (escape_kernel)
crowd_start = crowd_place = crowd_react = crowd_advance = crowd_max_speed = unbound
first_contact = period_fate = escapes_from = unbound


def _walk_crowd(state, obs, setup, traces, e, steps):
    """Move the crowd ``steps`` periods on from its start, beside the traced robot."""
    for j in range(steps):
        crowd_place(state, obs, j * setup.sim.dt)
        rvx, rvy = heading_velocity(setup.robot.speed, traces[e, j, T_THETA])
        crowd_react(state, obs, setup, traces[e, j, T_X], traces[e, j, T_Y], rvx, rvy)
        crowd_advance(state, setup.sim.dt)


def _search_episode(
    e,
    setups,
    controls,
    search,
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
    seeds,
    poses,
    traces,
    steps_taken,
    lookback,
    horizon,
    out,
):
    """Template of one episode's searches; ``crowd_*`` and ``first_contact`` are bound.

    ``search`` = ``(cell_xy, cell_theta, max_frontier)``; ``traces`` (E, steps + 1,
    N_TRACE) the episode's robot trace; ``steps_taken[e]`` its periods (it collided
    during the last one or at the sample after it); ``lookback`` and ``horizon`` in
    periods. Along the robot's own trajectory escapability can only be lost (an escape
    from step k + 1 is one from k), so the point of no return is found by bisection.
    """
    setup = setups[0]
    dt = setup.sim.dt
    n_steps = steps_taken[e]
    crowd = CrowdInputs(
        anchors, discs, disc_group, walls, wall_discs, counts, track_x, track_y, t0, agents
    )
    # 1. the obstacle touched: walk the episode to its contact
    obs, state = crowd_start(crowd, setup, e, seeds[e])
    speed_cap = crowd_max_speed(state, obs)
    hit = -1
    for j in range(n_steps + 1):
        crowd_place(state, obs, j * dt)
        x, y, theta = traces[e, j, T_X], traces[e, j, T_Y], traces[e, j, T_THETA]
        if j == n_steps:
            hit = nearest_obstacle(obs, x, y)  # an overlap at the sample
            break
        touch, _, touched = first_contact(
            state,
            obs,
            x,
            y,
            theta,
            traces[e, j, T_U],
            setup.robot.speed,
            setup.robot.radius,
            j * dt,
            dt,
            speed_cap,
            every_disc(obs),
        )
        if touch <= dt:
            hit = touched
            break
        rvx, rvy = heading_velocity(setup.robot.speed, theta)
        crowd_react(state, obs, setup, x, y, rvx, rvy)
        crowd_advance(state, dt)
    contact_step = j
    # 2. when it came into the scanner's range
    obs, state = crowd_start(crowd, setup, e, seeds[e])
    sensed = contact_step
    for j in range(contact_step + 1):
        crowd_place(state, obs, j * dt)
        if surface_distance(obs, hit, traces[e, j, T_X], traces[e, j, T_Y]) <= setup.sensor.range:
            sensed = j
            break
        rvx, rvy = heading_velocity(setup.robot.speed, traces[e, j, T_THETA])
        crowd_react(state, obs, setup, traces[e, j, T_X], traces[e, j, T_Y], rvx, rvy)
        crowd_advance(state, dt)
    k0 = max(sensed, contact_step - lookback)
    k_end = min(contact_step + horizon, setup.sim.max_steps)
    out[e, X_HIT], out[e, X_SENSED], out[e, X_REFERENCE], out[e, X_END] = hit, sensed, k0, k_end
    out[e, X_CONTACT] = contact_step
    # 3. the searches: from k0, then the point of no return between k0 and the contact
    escaped, peak, coarsened = escapes_from(
        e,
        k0,
        k_end,
        setup,
        controls,
        search,
        crowd,
        seeds,
        poses,
        traces,
    )
    out[e, X_ESCAPED] = 1 if escaped else 0
    lo, hi = k0, contact_step + 1  # escapable at lo; the first step without escape in (lo, hi]
    if not escaped:
        hi = k0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        ok, p, c = escapes_from(
            e,
            mid,
            k_end,
            setup,
            controls,
            search,
            crowd,
            seeds,
            poses,
            traces,
        )
        peak, coarsened = max(peak, p), coarsened + c
        if ok:
            lo = mid
        else:
            hi = mid
    out[e, X_NO_RETURN] = hi
    out[e, X_PEAK], out[e, X_COARSENED] = peak, coarsened


def _escapes_from(e, k0, k_end, setup, controls, search, crowd, seeds, poses, traces):
    """Whether an escape exists from the robot's traced state at step ``k0`` that touches
    nothing until ``k_end`` (or enters the target first); also the largest frontier and
    the times the cells were doubled. Probes first (each pair of controls, switched
    after a few periods; they decide most escapable states at once), then the
    breadth-first search."""
    dt = setup.sim.dt
    speed, radius, u_max = setup.robot.speed, setup.robot.radius, setup.robot.max_turn_rate
    turn_radius = speed / u_max
    target = (poses[e, S_TARGET_X], poses[e, S_TARGET_Y], setup.world.target_radius)
    cell_xy, cell_theta, max_frontier = search[0], search[1], int(search[2])
    n_controls = controls.shape[0]
    start = (traces[e, k0, T_X], traces[e, k0, T_Y], traces[e, k0, T_THETA])
    # probes: control a for `switch` periods, then b
    n_switch = PROBE_SWITCHES.shape[0]
    n_probe = n_controls * n_controls * n_switch
    px, py, pth = np.full(n_probe, start[0]), np.full(n_probe, start[1]), np.full(n_probe, start[2])
    alive = np.ones(n_probe, dtype=np.bool_)
    obs, state = crowd_start(crowd, setup, e, seeds[e])
    speed_cap = crowd_max_speed(state, obs)
    _walk_crowd(state, obs, setup, traces, e, k0)
    any_alive = True
    for k in range(k0, k_end):
        crowd_place(state, obs, k * dt)
        any_alive = False
        for q in range(n_probe):
            if not alive[q]:
                continue
            if speed_cap == 0.0 and circling_clear(obs, px[q], py[q], pth[q], turn_radius, radius):
                return True, 1, 0
            a, rest = divmod(q, n_controls * n_switch)
            b, switch = divmod(rest, n_switch)
            u = (controls[a] if k - k0 < PROBE_SWITCHES[switch] else controls[b]) * u_max
            fate, x1, y1, th1 = period_fate(
                state,
                obs,
                px[q],
                py[q],
                pth[q],
                u,
                speed,
                radius,
                k * dt,
                dt,
                speed_cap,
                target,
            )
            if fate == FATE_TARGET:
                return True, 1, 0
            alive[q] = fate == FATE_MOVED
            px[q], py[q], pth[q] = x1, y1, th1
            any_alive = any_alive or alive[q]
        if not any_alive:
            break
        rvx, rvy = heading_velocity(setup.robot.speed, pth[0])
        crowd_react(state, obs, setup, px[0], py[0], rvx, rvy)
        crowd_advance(state, dt)
    if any_alive:
        crowd_place(state, obs, k_end * dt)
        for q in range(n_probe):
            if alive[q] and clear_at(obs, px[q], py[q], radius):
                return True, 1, 0
    # breadth-first over periods
    obs, state = crowd_start(crowd, setup, e, seeds[e])
    _walk_crowd(state, obs, setup, traces, e, k0)
    fx, fy, fth = np.empty(max_frontier), np.empty(max_frontier), np.empty(max_frontier)
    nx = np.empty(max_frontier * n_controls)
    ny = np.empty(max_frontier * n_controls)
    nth = np.empty(max_frontier * n_controls)
    fx[0], fy[0], fth[0] = start
    n, peak, coarsened = 1, 1, 0
    for k in range(k0, k_end):
        crowd_place(state, obs, k * dt)
        m = 0
        for s in range(n):
            if speed_cap == 0.0 and circling_clear(obs, fx[s], fy[s], fth[s], turn_radius, radius):
                return True, peak, coarsened
            for c in range(n_controls + (1 if k == k0 else 0)):
                # from k0 the robot's own control too: an escape from k0 + 1 is then one from k0
                u = controls[c] * u_max if c < n_controls else traces[e, k0, T_U]
                fate, x1, y1, th1 = period_fate(
                    state,
                    obs,
                    fx[s],
                    fy[s],
                    fth[s],
                    u,
                    speed,
                    radius,
                    k * dt,
                    dt,
                    speed_cap,
                    target,
                )
                if fate == FATE_TARGET:
                    return True, peak, coarsened
                if fate == FATE_MOVED:
                    nx[m], ny[m], nth[m] = x1, y1, th1
                    m += 1
        if m == 0:
            return False, peak, coarsened
        cxy, cth = cell_xy, cell_theta
        if m > max_frontier:  # too many cells: coarser ones until the frontier fits
            while np.unique(cell_keys(nx, ny, nth, m, cxy, cth)).shape[0] > max_frontier:
                cxy, cth = 2.0 * cxy, 2.0 * cth
                coarsened += 1
        n = merge_cells(nx, ny, nth, m, cxy, cth, fx, fy, fth)
        peak = max(peak, n)
        rvx, rvy = heading_velocity(setup.robot.speed, fth[0])
        crowd_react(state, obs, setup, fx[0], fy[0], rvx, rvy)
        crowd_advance(state, dt)
    crowd_place(state, obs, k_end * dt)
    for s in range(n):  # survived every period: clear at the last sample too?
        if clear_at(obs, fx[s], fy[s], radius):
            return True, peak, coarsened
    return False, peak, coarsened


def _period_fate(state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap, target):
    """One period under ``u``: FATE_TARGET (the target entered before any contact),
    FATE_CONTACT or FATE_MOVED, and the pose after it."""
    near = every_disc(obs)
    touch, _, _ = first_contact(state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap, near)
    if first_entry(x, y, theta, u, speed, dt, target[0], target[1], target[2]) < touch:
        return FATE_TARGET, x, y, theta
    if touch <= dt:
        return FATE_CONTACT, x, y, theta
    x1, y1, th1 = dubins_step(x, y, theta, u, speed, dt)
    return FATE_MOVED, x1, y1, th1


@functools.cache
def escape_kernel(crowd_model: types.ModuleType):
    """The compiled escape search for one crowd model.

    Returns
    -------
    callable
        ``kernel(setup, controls, search, *crowd, seeds, poses, traces, steps_taken,
        lookback, horizon, out)``: a one-element SETUP array, the control set as
        fractions of ``U_max``, ``(cell_xy, cell_theta, max_frontier)`` (float array),
        the fields of :class:`~navexp.kernels.records.CrowdInputs`, kernel seeds (uint64), poses, robot
        traces, each episode's periods, ``lookback`` and ``horizon`` in periods, and
        ``out`` (E, N_ESCAPE) float.
    """
    short = crowd_model.__name__.rsplit(".", 1)[-1]
    bound = dict(
        _search_episode.__globals__,
        first_contact=contact_kernels(crowd_model)[0],
        crowd_start=crowd_model.start,
        crowd_place=crowd_model.place,
        crowd_react=crowd_model.react,
        crowd_advance=crowd_model.advance,
        crowd_max_speed=crowd_model.max_speed,
    )
    for name, template in (
        ("_walk_crowd", _walk_crowd),
        ("period_fate", _period_fate),
        ("escapes_from", _escapes_from),
    ):
        bound[name] = jit(bind(template, bound, f"{name.lstrip('_')}_{short}"))
    one = jit(bind(_search_episode, bound, f"search_escape_{short}_one"), by_address=True)
    return EpisodeLoop(search_episodes, one, search_episode_types)
