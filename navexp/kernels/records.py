"""What the kernels take and give: typed records and the column layout of their arrays.

Scalar parameters travel as records: NumPy structured dtypes, one per concern
(:data:`ROBOT`, :data:`SENSOR`, :data:`SIM`, :data:`WORLD`, nested in
:data:`SETUP`; each controller has its ``PARAMS`` dtype in its kernel module),
so a kernel reads ``setup.robot.speed``, typed (float, int or bool), never a
slot of a vector. Python builds them with :func:`record`. They are records
rather than named tuples because numba cannot pass a tuple into a ``prange``
region (numba issue 5282); the episode kernel takes them as one-element arrays
and reads element 0 inside the loop.

Per-episode inputs are padded arrays (:class:`CrowdInputs`, the pose array)
whose columns are named below; the obstacles an episode sees at one instant
are :class:`Obstacles`, a structure of arrays filled by the crowd model. Both
are named tuples built inside the episode loop.
"""

from typing import NamedTuple

import numpy as np

from navexp.kernels.jit import jit
from navexp.metrics import KERNEL_METRICS

ROBOT = np.dtype(
    [
        ("speed", np.float64),  # V, m/s
        ("max_turn_rate", np.float64),  # U_max, rad/s
        ("radius", np.float64),  # m: d(t) <= radius is a collision
    ],
    align=True,
)
SENSOR = np.dtype(
    [
        ("range", np.float64),  # R_s, m
        ("fov", np.float64),  # field of view, rad (beam directions: an array of their own)
        ("noise_std", np.float64),  # m, Gaussian range noise
        ("dropout", np.float64),  # probability that a beam returns nothing
    ],
    align=True,
)
SIM = np.dtype(
    [
        ("dt", np.float64),  # sampling period, s
        ("max_steps", np.int64),  # control periods before a timeout
        ("stop_on_collision", np.bool_),
        ("collision_rule", np.int64),  # index in COLLISION_RULES (navexp.config.groups)
    ],
    align=True,
)
WORLD = np.dtype(
    [
        ("target_radius", np.float64),  # R_T, m
        ("x_min", np.float64),  # region whose edges linear obstacles reflect off, m
        ("x_max", np.float64),
        ("y_min", np.float64),
        ("y_max", np.float64),
        ("frame_dt", np.float64),  # s between recorded frames (replayed crowds)
    ],
    align=True,
)
CROWD = np.dtype(
    [
        ("robot_visible", np.bool_),  # reactive crowds see the robot as an agent
        ("robot_velocity_rule", np.int64),  # index in ROBOT_VELOCITY_RULES: what they see
        (
            "goal_mode",
            np.int64,
        ),  # GOAL_STOP | GOAL_REDRAW | GOAL_LEAVE: what an agent does at its goal
        ("orca_neighbor_dist", np.float64),  # m, ORCA: neighbours considered within this
        ("orca_max_neighbors", np.int64),  # ORCA: at most this many, nearest first
        ("orca_time_horizon", np.float64),  # s, ORCA: horizon of the half-planes
        ("orca_safety_space", np.float64),  # m, ORCA: added to every radius it sees
        ("orca_radius_buffer", np.float64),  # m, ORCA: added too (CrowdNav: 0.01)
        ("orca_goal_approach", np.int64),  # index in ORCA_GOAL_APPROACHES
        ("sf_relaxation_time", np.float64),  # s, social force: tau of the goal term
        ("sf_social_factor", np.float64),  # social force: agent-agent term factor
        ("sf_lambda_importance", np.float64),  # social force: weight of relative velocity
        ("sf_gamma", np.float64),  # social force: B = gamma |D|
        ("sf_n", np.float64),  # social force: angular decay of the sideways term
        ("sf_n_prime", np.float64),  # social force: angular decay of the velocity term
        ("sf_obstacle_factor", np.float64),  # social force: wall term factor
        ("sf_obstacle_sigma", np.float64),  # m, social force: wall term length scale
        ("sf_obstacle_threshold", np.float64),  # m, social force: wall points beyond are ignored
        ("sf_max_speed_multiplier", np.float64),  # social force: speed cap / preferred speed
        ("sf_wrap_angle", np.bool_),  # social force: theta wrapped into (-pi, pi] (Moussaid)
    ],
    align=True,
)
SETUP = np.dtype(
    [("robot", ROBOT), ("sensor", SENSOR), ("sim", SIM), ("world", WORLD), ("crowd", CROWD)],
    align=True,
)
"""The fixed records of a batch, passed to every kernel as one argument."""


def record(dtype: np.dtype, **values) -> np.ndarray:
    """A one-element structured array of ``dtype`` with every field given by name.

    Nested fields take a record (a one-element array or its element). Raises
    ``TypeError`` on a missing or unknown field, so no field is left at zero.
    """
    names = set(dtype.names)
    if set(values) != names:
        missing, unknown = sorted(names - set(values)), sorted(set(values) - names)
        raise TypeError(f"record fields: missing {missing}, unknown {unknown}")
    out = np.zeros(1, dtype)
    for name, value in values.items():
        out[0][name] = value[0] if isinstance(value, np.ndarray) and value.dtype.names else value
    return out


class CrowdInputs(NamedTuple):
    """Initial crowd states of a batch of episodes, padded to the largest episode.

    Attributes
    ----------
    anchors : ndarray, shape (E, A, N_ANCHOR)
        Moving anchors (linear motion).
    discs : ndarray, shape (E, D, N_DISC)
        Discs around the anchors; discs of one obstacle are consecutive.
    disc_group : ndarray of int64, shape (E, D)
        Anchor of each disc (linear motion) or track column (replay).
    walls : ndarray, shape (E, W, 4)
        Static segments ``x0, y0, x1, y1``, m.
    wall_discs : ndarray, shape (E, WD, 2)
        Wall segments sampled into disc centres (what the VO baseline is given).
    counts : ndarray of int64, shape (E, N_COUNTS)
        Rows of each array that belong to the episode.
    track_x, track_y : ndarray, shape (F, P)
        Recorded positions (replay), NaN where absent.
    t0 : ndarray, shape (E,)
        Start time in the recording, s (replay).
    agents : ndarray, shape (E, N, N_AGENT)
        Initial states of reactive agents (``orca``, ``social_force``); discs ``i`` of
        the episode are agents ``i``.
    """

    anchors: np.ndarray
    discs: np.ndarray
    disc_group: np.ndarray
    walls: np.ndarray
    wall_discs: np.ndarray
    counts: np.ndarray
    track_x: np.ndarray
    track_y: np.ndarray
    t0: np.ndarray
    agents: np.ndarray


def padded_crowd(
    episodes: int, anchors: int, discs: int, walls: int, wall_discs: int, track_x, track_y
) -> CrowdInputs:
    """Zeroed :class:`CrowdInputs` of ``episodes`` episodes, each block padded to the given
    rows (at least one), with the scenario's tracks."""
    anchors, discs, walls, wall_discs = (max(k, 1) for k in (anchors, discs, walls, wall_discs))
    return CrowdInputs(
        anchors=np.zeros((episodes, anchors, N_ANCHOR)),
        discs=np.zeros((episodes, discs, N_DISC)),
        disc_group=np.zeros((episodes, discs), dtype=np.int64),
        walls=np.zeros((episodes, walls, 4)),
        wall_discs=np.zeros((episodes, wall_discs, 2)),
        counts=np.zeros((episodes, N_COUNTS), dtype=np.int64),
        track_x=track_x,
        track_y=track_y,
        t0=np.zeros(episodes),
        agents=np.zeros((episodes, discs, N_AGENT)),
    )


class Obstacles(NamedTuple):
    """The obstacles of one episode at one instant (structure of arrays, filled in place).

    A disc of radius <= 0 is absent. ``group_vx``, ``group_vy`` are the velocities
    of the anchors (a group's velocity, for the VO baseline's enclosing circles).
    """

    x: np.ndarray  # (D,) m
    y: np.ndarray
    vx: np.ndarray  # (D,) m/s
    vy: np.ndarray
    radius: np.ndarray  # (D,) m
    group: np.ndarray  # (D,) int64: discs of one group are consecutive and share it
    count: int
    group_vx: np.ndarray  # (A,) m/s
    group_vy: np.ndarray
    walls: np.ndarray  # (W, 4) segments, m
    n_walls: int
    wall_discs: np.ndarray  # (WD, 2) disc centres along the walls, m
    n_wall_discs: int


# outcome codes (navexp.sim.outcome.Outcome mirrors them)
OUTCOME_SUCCESS = 0
OUTCOME_COLLISION = 1
OUTCOME_TIMEOUT = 2

# metric columns of the per-episode output array (E, N_METRICS): navexp.metrics declares them
M_TIME_TO_GOAL = KERNEL_METRICS.index("time_to_goal")
M_PATH_LENGTH = KERNEL_METRICS.index("path_length")
M_PATH_EFFICIENCY = KERNEL_METRICS.index("path_efficiency")
M_MIN_CLEARANCE = KERNEL_METRICS.index("min_clearance")
M_UNSAFE_TIME = KERNEL_METRICS.index("unsafe_time")
M_MEAN_ABS_TURN_RATE = KERNEL_METRICS.index("mean_abs_turn_rate")
M_STEPS = KERNEL_METRICS.index("steps")
M_CROWD_MIN_SEPARATION = KERNEL_METRICS.index("crowd_min_separation")
M_CROWD_COLLISIONS = KERNEL_METRICS.index("crowd_collisions")
M_CONTACT_BEARING = KERNEL_METRICS.index("contact_bearing")
M_OBSTACLE_CLOSING_SPEED = KERNEL_METRICS.index("obstacle_closing_speed")
M_ROBOT_CLOSING_SPEED = KERNEL_METRICS.index("robot_closing_speed")
N_METRICS = len(KERNEL_METRICS)

# trace columns of the per-step robot trace (E, steps + 1, N_TRACE)
T_X = 0
T_Y = 1
T_THETA = 2
T_U = 3
T_CLEARANCE = 4
N_TRACE = 5

# columns of the anchor array
A_X = 0  # m
A_Y = 1  # m
A_VX = 2  # m/s
A_VY = 3  # m/s
N_ANCHOR = 4

# columns of the disc array
D_OFF_X = 0  # m, offset from the anchor
D_OFF_Y = 1  # m
D_AMP = 2  # m, jitter amplitude
D_FREQ = 3  # rad/s, jitter angular frequency
D_PHASE = 4  # rad, jitter phase
D_RADIUS = 5  # m
N_DISC = 6

# columns of the agent array of reactive crowds (E, N, N_AGENT)
G_X = 0  # m, start
G_Y = 1
G_VX = 2  # m/s, initial velocity
G_VY = 3
G_GOAL_X = 4  # m, goal
G_GOAL_Y = 5
G_RADIUS = 6  # m
G_SPEED = 7  # m/s, preferred speed
G_ENTER = 8  # s after the episode's start at which the agent appears
N_AGENT = 9

# what a reactive agent does at its goal
GOAL_STOP = 0  # stays (crossing scenarios)
GOAL_REDRAW = 1  # walks on to a new goal drawn in the region (crowd)
GOAL_LEAVE = 2  # leaves the scene (pedestrians: where the recording lost it)

# columns of the counts array
C_ANCHORS = 0
C_DISCS = 1
C_WALLS = 2
C_WALL_DISCS = 3
N_COUNTS = 4

# columns of the pose array (E, N_POSE)
S_X = 0  # m, start
S_Y = 1  # m
S_THETA = 2  # rad
S_TARGET_X = 3  # m
S_TARGET_Y = 4  # m
N_POSE = 5


@jit
def obstacles_for(crowd, e, group_vx, group_vy):
    """Fresh :class:`Obstacles` arrays for episode ``e`` (all absent until a crowd model fills them)."""
    n = crowd.discs.shape[1]
    return Obstacles(
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.zeros(n),
        crowd.disc_group[e],
        crowd.counts[e, C_DISCS],
        group_vx,
        group_vy,
        crowd.walls[e],
        crowd.counts[e, C_WALLS],
        crowd.wall_discs[e],
        crowd.counts[e, C_WALL_DISCS],
    )
