"""Named slots of the float parameter vector and the metric columns a kernel writes.

A Python wrapper packs the typed config into one ``float64`` vector
(:func:`navexp.batch.pack_params`); kernels read it by these names, never by
bare numbers.
"""

# parameter vector slots
P_SPEED = 0  # robot.speed, m/s
P_MAX_TURN_RATE = 1  # robot.max_turn_rate, rad/s
P_RADIUS = 2  # robot.radius, m
P_DT = 3  # sim.dt, s
P_MAX_STEPS = 4  # number of control periods before timeout
P_STOP_ON_COLLISION = 5  # 1.0 or 0.0
P_RANGE = 6  # sensor.range, m
P_FOV = 7  # sensor.fov, rad
P_NOISE_STD = 8  # sensor.noise_std, m
P_DROPOUT = 9  # sensor.dropout, probability
P_D_SAFE = 10  # controller.d_safe, m
P_LOOK_AHEAD = 11  # controller.look_ahead, m
P_GAIN = 12  # controller.gain, 1/s
P_FALLBACK = 13  # FALLBACK_LONGEST_RANGE or FALLBACK_TURN
P_HORIZON = 14  # controller.horizon, s
P_CANDIDATES = 15  # controller.candidates
P_VO_SHAPE = 16  # SHAPE_ENCLOSING or SHAPE_MEMBERS
P_VELOCITY_NOISE_STD = 17  # controller.velocity_noise_std, m/s
P_TARGET_RADIUS = 18  # scenario.target_radius, m
P_X_MIN = 19  # obstacle region, m (obstacles reflect off its edges)
P_X_MAX = 20
P_Y_MIN = 21
P_Y_MAX = 22
P_FRAME_DT = 23  # s between recorded frames (pedestrian replay)
P_WALL_DISC_RADIUS = 24  # controller.wall_disc_radius, m (VO sees walls as discs)
P_ORBIT_ESCAPE = 25  # controller.orbit_escape (integrated), 1.0 or 0.0
N_PARAMS = 26

FALLBACK_LONGEST_RANGE = 0.0
FALLBACK_TURN = 1.0
SHAPE_ENCLOSING = 0.0
SHAPE_MEMBERS = 1.0

# controllers and motion models (compile-time constants of an episode kernel)
CONTROLLER_INTEGRATED = 0
CONTROLLER_VO = 1
MOTION_LINEAR = 0  # discs around anchors moving linearly, reflecting off the region
MOTION_REPLAY = 1  # recorded tracks, linearly interpolated

# outcome codes (navexp.outcome.Outcome mirrors them)
OUTCOME_SUCCESS = 0
OUTCOME_COLLISION = 1
OUTCOME_TIMEOUT = 2

# metric columns of the per-episode output array
M_TIME_TO_GOAL = 0  # s, NaN unless success
M_PATH_LENGTH = 1  # m
M_PATH_EFFICIENCY = 2  # straight-line distance to the target boundary / path length
M_MIN_CLEARANCE = 3  # m, min over time of d(t)
M_UNSAFE_TIME = 4  # s with d(t) < d_safe
M_MEAN_ABS_TURN_RATE = 5  # rad/s
M_STEPS = 6  # control periods executed
N_METRICS = 7

# trace columns of the per-step robot trace
T_X = 0
T_Y = 1
T_THETA = 2
T_U = 3
T_CLEARANCE = 4
N_TRACE = 5

# columns of the per-episode anchor array (E, A, N_ANCHOR)
A_X = 0  # m
A_Y = 1  # m
A_VX = 2  # m/s
A_VY = 3  # m/s
N_ANCHOR = 4

# columns of the per-episode disc array (E, D, N_DISC)
D_OFF_X = 0  # m, offset from the anchor
D_OFF_Y = 1  # m
D_AMP = 2  # m, jitter amplitude
D_FREQ = 3  # rad/s, jitter angular frequency
D_PHASE = 4  # rad, jitter phase
D_RADIUS = 5  # m
N_DISC = 6

# columns of the per-episode counts (E, N_COUNTS)
C_ANCHORS = 0
C_DISCS = 1
C_WALLS = 2
C_WALL_DISCS = 3
N_COUNTS = 4

# columns of the per-episode poses (E, N_POSE)
S_X = 0  # m, start
S_Y = 1  # m
S_THETA = 2  # rad
S_TARGET_X = 3  # m
S_TARGET_Y = 4  # m
N_POSE = 5
