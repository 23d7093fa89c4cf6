"""Scenes, reference simulators and configs shared by the reactive-crowd tests."""

import logging
import math

import numpy as np
import pyrvo

from navexp.kernels import records as R
from navexp.run_config import config_from_dict, validate
from navexp.scenarios import EpisodeSample
from navexp.sim.batch import crowd_record
from navexp.sim.scenario import scenario_of

logging.getLogger("root").setLevel(logging.WARNING)  # PySocialForce sets its logger to DEBUG
RVO_PARAMS = (10.0, 10, 5.0, 5.0)  # neighbor_dist, max_neighbors, time_horizon, time_horizon_obst
WALLS = np.array([[-6.0, -3.0, 6.0, -3.0], [-6.0, 3.0, 6.0, 3.0]])  # ours: x0, y0, x1, y1
PSF_WALLS = [(w[0], w[2], w[1], w[3]) for w in WALLS]  # PySocialForce: x0, x1, y0, y1


def crossing_cfg(model="orca", **scenario):
    return validate(
        config_from_dict(
            {
                "scenario": {"name": "circle_crossing", "crowd_model": model, **scenario},
                "sim": {"max_time": 25.0, "progress": False},
            }
        )
    )


def agent_sample(pos, vel, goals, radius, speed, walls=None):
    """An episode of hand-placed agents (the robot's pose is the crossing's)."""
    n = len(pos)
    agents = np.zeros((n, R.N_AGENT))
    agents[:, [R.G_X, R.G_Y]] = pos
    agents[:, [R.G_VX, R.G_VY]] = vel
    agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] = goals
    agents[:, R.G_RADIUS] = radius
    agents[:, R.G_SPEED] = speed
    discs = np.zeros((n, R.N_DISC))
    discs[:, R.D_RADIUS] = radius
    return EpisodeSample(
        pose=np.array([0.0, -4.0, math.pi / 2, 0.0, 4.0]),
        discs=discs,
        disc_group=np.arange(n),
        agents=agents,
        walls=np.zeros((0, 4)) if walls is None else walls,
    )


def random_scene(rng, n, half=5.0):
    """``n`` agents without overlaps in a square, heading across it, moving already."""
    pos = np.empty((0, 2))
    while len(pos) < n:
        p = rng.uniform(-half, half, 2)
        if len(pos) == 0 or np.hypot(*(pos - p).T).min() > 0.75:
            pos = np.vstack([pos, p])
    goals = -pos + rng.normal(0.0, 0.5, (n, 2))
    return (
        pos,
        rng.uniform(-0.5, 0.5, (n, 2)),
        goals,
        rng.uniform(0.2, 0.35, n),
        rng.uniform(0.8, 1.5, n),
    )


def preferred(p, goal, speed, dt):
    d = goal - p
    dist = math.hypot(*d)
    return d / dt if dist < speed * dt else speed * d / dist


def rvo_simulator(pos, vel, radius, speed, dt, buffer=0.0):
    sim = pyrvo.RVOSimulator(dt, *RVO_PARAMS, 0.3, 1.0)
    for i in range(len(pos)):
        sim.add_agent(
            tuple(pos[i]), *RVO_PARAMS, float(radius[i]) + buffer, float(speed[i]), tuple(vel[i])
        )
    return sim


def rvo_positions(sim, n):
    return np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])


def rvo_trajectory(pos, vel, goals, radius, speed, steps, dt):
    """RVO2's positions with our preferred-velocity rule (from its own positions)."""
    sim = rvo_simulator(pos, vel, radius, speed, dt)
    out = [rvo_positions(sim, len(pos))]
    for _ in range(steps):
        for i, p in enumerate(out[-1]):
            sim.set_agent_pref_velocity(i, tuple(preferred(p, goals[i], speed[i], dt)))
        sim.do_step()
        out.append(rvo_positions(sim, len(pos)))
    return np.array(out)


def pairwise_min_separation(xy, radius):
    """Smallest |c_i - c_j| - r_i - r_j over agents and samples (plain NumPy)."""
    d = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
    d -= radius[None, :, None] + radius[None, None, :]
    n = xy.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return np.nanmin(d)


def social_force_record(**keys):
    cfg = config_from_dict(
        {"scenario": {"name": "circle_crossing", "crowd_model": "social_force", **keys}}
    )
    return crowd_record(cfg.scenario, scenario_of(cfg))[0]


def psf_config(tmp_path, dt):
    """PySocialForce's settings for our step: its pedestrians read ``step_width`` (0.4 s
    unless given) and ``agent_radius`` from the top level of the file, not ``[scene]``."""
    path = tmp_path / "psf.toml"
    path.write_text(f"step_width = {dt}\nagent_radius = 0.35\n[scene]\nenable_group = false\n")
    return str(path)


def crowdnav_preferred(p, goal):
    """CrowdNav's preferred velocity (policy/orca.py), as it writes it in NumPy."""
    velocity = np.array((goal[0] - p[0], goal[1] - p[1]))
    speed = np.linalg.norm(velocity)
    return velocity / speed if speed > 1 else velocity
