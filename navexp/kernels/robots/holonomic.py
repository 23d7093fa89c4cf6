"""Robot model ``holonomic``: CrowdNav's holonomic robot, a velocity command
``(vx, vy)`` with ``|v| <= v_pref`` (``robot.speed``), held over the period.

The robot moves one straight segment ``p + v dt`` (CrowdNav's ``Agent.compute_position``
for ``kinematics = holonomic``); a command longer than ``v_pref`` is scaled to
``v_pref``. Its heading is the direction of its last non-zero velocity (the
sampled heading before it first moves): it has no turn-rate bound
(``robot.max_turn_rate`` does not apply). It starts at rest, as CrowdNav's robot.
The episode loop's exact contacts and target entry are those of the segment.
"""

import math

from navexp.kernels.jit import jit

ACTION = "(vx, vy): the velocity, m/s, a pair of floats"
CONSTANT_SPEED = False  # path length = the sum of |v| dt


@jit
def start_speed(setup):
    """The robot's speed at the first sample, m/s: at rest."""
    return 0.0


@jit
def motion(setup, theta, speed, action):
    """The period's motion of velocity ``action``: ``(heading, speed, 0)``, ``|v|``
    clipped to ``v_pref``; the heading is kept when the command is zero."""
    vx, vy = action
    norm = math.sqrt(vx * vx + vy * vy)
    if norm == 0.0:
        return theta, 0.0, 0.0
    return math.atan2(vy, vx), min(norm, setup.robot.speed), 0.0
