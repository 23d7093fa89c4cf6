"""A controller that costs next to nothing, for the benchmark's floor of a step: it
observes nothing and turns toward the target, ``u = wrap(bearing of the target -
theta) / dt`` (the Dubins car clips it to ``U_max``).

The episode kernel built on it (:func:`navexp.bench.crowd_benchmark.floor_rate`) runs
everything of a robot step but a controller's own work: the crowd's placement and
reaction, the clearance, the contact search, the robot's move and the metrics. Its
robot-steps per second bound what any controller can reach in that scene. It follows
the controller contract (:data:`navexp.contracts.CONTROLLER`) but is not registered:
it is no controller a study would run.
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.geometry import wrap_angle
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import record

PARAMS = np.dtype([("d_safe", np.float64)], align=True)


class Workspace(NamedTuple):
    """One episode's scratch arrays (this controller needs none)."""

    unused: np.ndarray


def params(run) -> np.ndarray:
    """The kernel's record of a validated run: its controller's ``d_safe``."""
    return record(PARAMS, d_safe=run.controller.d_safe)


@jit
def workspace(p, setup, beams, obs):
    """No scratch: one unused element."""
    return Workspace(np.zeros(1))


@jit_borrowing
def observe(p, setup, x, y, theta, obs, seed, step, ws):
    """It is given nothing of the obstacles."""


@jit_borrowing
def decide(p, setup, x, y, theta, target_x, target_y, seed, step, ws):
    """The turn rate (rad/s) that would face the target after one period, unclipped."""
    return wrap_angle(math.atan2(target_y - y, target_x - x) - theta) / setup.sim.dt
