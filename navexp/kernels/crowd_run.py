"""A crowd model on its own: its episodes stepped without a controller, the robot moved
along given poses (for the checks against the reference libraries and the crowd
benchmark).

``crowd_kernel(module)(setup, *crowd, seeds, robot_poses, steps, out)`` runs
``steps`` periods of every episode, serially, calling the model's ``place``,
``react`` (seeing the robot at ``robot_poses[e, step]``) and ``advance`` as the
episode loop does; ``out[e, step, i]`` gets disc ``i``'s position (NaN where
absent) while ``step < out.shape[1]``.
"""

import functools
import math
import types

from navexp.kernels.binding import bind, unbound
from navexp.kernels.dubins import heading_velocity
from navexp.kernels.jit import jit
from navexp.kernels.records import CrowdInputs

# the crowd model's hooks the template calls (bound by crowd_kernel)
crowd_start = crowd_place = crowd_react = crowd_advance = unbound


def _run_crowd(
    setups,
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
    robot_poses,
    steps,
    out,
):
    """Template: ``crowd_start``, ``crowd_place``, ``crowd_react``, ``crowd_advance`` are bound."""
    setup = setups[0]
    dt = setup.sim.dt
    crowd = CrowdInputs(
        anchors, discs, disc_group, walls, wall_discs, counts, track_x, track_y, t0, agents
    )
    for e in range(seeds.shape[0]):
        obs, state = crowd_start(crowd, setup, e, seeds[e])
        for step in range(steps + 1):
            crowd_place(state, obs, step * dt)
            if step < out.shape[1]:
                for i in range(obs.count):
                    present = obs.radius[i] > 0.0
                    out[e, step, i, 0] = obs.x[i] if present else math.nan
                    out[e, step, i, 1] = obs.y[i] if present else math.nan
            if step == steps:
                break
            x, y, theta = robot_poses[e, step, 0], robot_poses[e, step, 1], robot_poses[e, step, 2]
            rvx, rvy = heading_velocity(setup.robot.speed, theta)
            crowd_react(state, obs, setup, x, y, rvx, rvy)
            crowd_advance(state, dt)


@functools.cache
def crowd_kernel(crowd_model: types.ModuleType):
    """The compiled crowd-only loop of one crowd model (see the module docstring)."""
    short = crowd_model.__name__.rsplit(".", 1)[-1]
    bound = dict(
        _run_crowd.__globals__,
        crowd_start=crowd_model.start,
        crowd_place=crowd_model.place,
        crowd_react=crowd_model.react,
        crowd_advance=crowd_model.advance,
    )
    return jit(bind(_run_crowd, bound, f"run_crowd_{short}"))
