"""Robot model ``dubins``: the Dubins car of the paper (eq. 1-3), constant speed ``V``
(``robot.speed``) and a turn rate ``|u| <= U_max`` (``robot.max_turn_rate``).

The action is the turn rate ``u`` (rad/s), held over the period: the robot moves one
exact arc (:func:`navexp.kernels.dubins.dubins_step`), a straight segment for
``u = 0``.
"""

from navexp.kernels.jit import jit

ACTION = "u: the turn rate, rad/s, a float"
CONSTANT_SPEED = True  # path length = periods x V x dt


@jit
def start_speed(setup):
    """The robot's speed at the first sample, m/s: ``V``."""
    return setup.robot.speed


@jit
def motion(setup, theta, speed, action):
    """The period's motion of turn rate ``action``: ``(heading, speed, turn_rate)``, with
    ``|u|`` clipped to ``U_max``."""
    u_max = setup.robot.max_turn_rate
    return theta, setup.robot.speed, min(max(action, -u_max), u_max)
