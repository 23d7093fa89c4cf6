"""The escape search (navexp.kernels.escape, navexp.analysis.avoidability): hand-derived thresholds,
a brute-force reference over every control sequence, the exact circle check."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from navexp import reference, run_batch
from navexp.analysis.avoidability import (
    classify_collisions,
    classify_study,
    search_chunk,
    search_settings,
)
from navexp.analysis.replay import resimulate
from navexp.errors import ConfigError
from navexp.kernels import escape as X
from navexp.kernels import escape_geometry as G
from navexp.kernels import records as R
from navexp.run_config import config_from_dict, validate
from navexp.scenarios import EpisodeSample
from navexp.sim.chunk import Chunk, episode_seeds, stack_samples
from navexp.sim.scenario import build_scenario
from navexp.study.store import read_study
from navexp.study.sweep_point import run_point
from tests.helpers.configs import make_config

ROBOT_R, DISC_R = 0.25, 0.5  # m: robot.radius default, the disc of the hand-built scenes


def run_config(robot=None, sim=None, **scenario):
    return validate(
        config_from_dict(
            {
                "scenario": {"name": "crowd", **scenario},
                "robot": robot or {},
                "sim": {"progress": False, **(sim or {})},
            }
        )
    )


def disc_ahead_search(cfg, distance, x0=2.0, **settings):
    """The search for a robot driving straight (+x, from x0) at a static disc whose centre is
    ``distance`` ahead; the collision happens where the straight path touches it."""
    anchors = np.zeros((1, R.N_ANCHOR))
    anchors[0, R.A_X] = x0 + distance
    discs = np.zeros((1, R.N_DISC))
    discs[0, R.D_RADIUS] = DISC_R
    sample = EpisodeSample(
        pose=np.array([x0, 0.0, 0.0, 19.0, 7.0]),
        anchors=anchors,
        discs=discs,
        disc_group=np.zeros(1, dtype=np.int64),
    )
    scenario = build_scenario(cfg.scenario, cfg.sim.max_time, cfg.robot.radius)
    chunk = Chunk(
        np.array([1]), sample.pose[None], stack_samples([sample], cfg, scenario), np.zeros(1)
    )
    step = cfg.robot.speed * cfg.sim.dt
    steps = int(math.floor((distance - DISC_R - ROBOT_R) / step + 1e-9)) + 1
    trace = np.zeros((1, 1001, R.N_TRACE))
    trace[0, :, R.T_X] = x0 + np.arange(1001) * step  # y, theta, u = 0: straight on
    return search_chunk(cfg, scenario, chunk, trace, np.array([steps]), **settings)[0]


@pytest.mark.parametrize("controls", [(-1.0, 0.0, 1.0), (-1.0, -0.5, 0.0, 0.5, 1.0)])
@pytest.mark.parametrize("u_max", [1.0, 0.5])
def test_a_disc_ahead_is_escapable_exactly_beyond_the_hand_derived_distance(controls, u_max):
    # Both full-turn circles (radius R = V / U_max, centres (0, +-R)) clear the disc iff
    # sqrt(D^2 + R^2) > R + r, r = disc + robot radius: D* = sqrt(r^2 + 2 R r). Closer,
    # every turn and the straight path touch it (from the sensing moment, 0 here).
    cfg = run_config(robot={"max_turn_rate": u_max}, obstacle_speed_max=0.0)
    r, turn = DISC_R + ROBOT_R, cfg.robot.speed / u_max
    threshold = math.sqrt(r * r + 2.0 * turn * r)
    far = disc_ahead_search(cfg, threshold * 1.005, controls=controls)
    near = disc_ahead_search(cfg, threshold * 0.995, controls=controls)
    assert far[X.X_SENSED] == near[X.X_SENSED] == 0  # within the 5 m range from the start
    assert far[X.X_ESCAPED] == 1
    assert near[X.X_ESCAPED] == 0


def test_the_point_of_no_return_of_a_straight_approach():
    # From 4 m away at 1 m/s the robot can escape while the remaining distance exceeds D*:
    # the first step without escape is ceil((4 - D*) / 0.1) = 26.
    cfg = run_config(obstacle_speed_max=0.0)
    r = DISC_R + ROBOT_R
    threshold = math.sqrt(r * r + 2.0 * r)
    out = disc_ahead_search(cfg, 4.0)
    assert out[X.X_ESCAPED] == 1
    assert out[X.X_NO_RETURN] == math.ceil((4.0 - threshold) / 0.1) == 26
    assert out[X.X_CONTACT] == 32  # the path touches at x = 2 + 4 - 0.75, in period 32


def test_circle_check_against_a_densely_sampled_circle():
    rng = np.random.default_rng(3)
    angles = np.linspace(0.0, 2 * math.pi, 20001)
    for _ in range(300):
        n = int(rng.integers(0, 4))
        xs, ys = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
        radii = rng.uniform(0.1, 0.6, n)
        walls = rng.uniform(-3, 3, (int(rng.integers(0, 2)), 4))
        obs = R.Obstacles(
            xs,
            ys,
            np.zeros(n),
            np.zeros(n),
            radii,
            np.arange(n),
            n,
            np.zeros(n),
            np.zeros(n),
            walls,
            len(walls),
            np.zeros((0, 2)),
            0,
        )
        x, y, theta = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)
        turn, left = rng.uniform(0.3, 2.0), bool(rng.integers(0, 2))
        sign = 1.0 if left else -1.0
        cx, cy = x - sign * turn * math.sin(theta), y + sign * turn * math.cos(theta)
        px, py = cx + turn * np.cos(angles), cy + turn * np.sin(angles)
        gaps = [np.hypot(px - xs[i], py - ys[i]) - radii[i] for i in range(n)]
        gaps += [
            reference.point_segment_distance(np.column_stack([px, py]), w[:2], w[2:]) for w in walls
        ]
        sampled = min((g.min() for g in gaps), default=math.inf) - ROBOT_R
        if abs(sampled) < 1e-3:
            continue  # grazing: sampling cannot tell
        assert G.circle_clear(obs, x, y, theta, turn, left, ROBOT_R) == (sampled > 0.0)


def test_merging_keeps_one_state_per_cell():
    xs = np.array([0.001, 0.004, 0.011, 0.001, 0.001])
    ys = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    ths = np.array([0.0, 0.0, 0.0, 0.02, 0.001])
    out = np.empty((3, 5))
    kept = G.merge_cells(xs, ys, ths, 5, 0.01, 0.01, *out)
    cells = {
        (math.floor(a / 0.01), math.floor((t + math.pi) / 0.01))
        for a, t in zip(xs, ths, strict=True)
    }
    assert kept == len(cells) == 3
    assert G.merge_cells(xs, ys, ths, 5, 1e-9, 1e-9, *out) == 5


def reference_escapes(cfg, sample, bounds, pose, k0, k_end, controls, first_u, taus):
    """Every sequence of ``controls * U_max`` (``first_u`` also in the first period) from
    ``pose`` at step ``k0``, depth first: does one touch nothing until ``k_end`` (sampled
    contacts) or enter the target first?"""
    dt, speed, rho, u_max = cfg.sim.dt, cfg.robot.speed, cfg.robot.radius, cfg.robot.max_turn_rate
    tx, ty, reach = sample.pose[3], sample.pose[4], cfg.scenario.target_radius
    anchors = sample.anchors.copy()
    for _ in range(k0):
        anchors = reference.advance_anchors(anchors, dt, bounds)

    def search(k, pose, anchors):
        if k == k_end:
            discs = reference.member_discs(k * dt, anchors, sample.discs, sample.disc_group)
            return reference.clearance(pose[0], pose[1], discs[:, [0, 1, 4]], sample.walls) > rho
        for u in [c * u_max for c in controls] + ([first_u] if k == k0 else []):
            gaps = reference.period_gaps(sample, anchors, k * dt, pose, u, speed, rho, bounds, taus)
            rx, ry = reference.arc_points(*pose, u, speed, taus)
            inside = np.flatnonzero(np.hypot(rx - tx, ry - ty) <= reach)
            touching = np.flatnonzero(gaps <= 0.0)
            if inside.size and (not touching.size or inside[0] < touching[0]):
                return True
            if not touching.size and search(
                k + 1,
                reference.dubins_exact(*pose, u, speed, dt),
                reference.advance_anchors(anchors, dt, bounds),
            ):
                return True
        return False

    return search(k0, pose, anchors)


def test_search_matches_every_control_sequence_on_collisions_among_moving_obstacles():
    # real collisions of the integrated controller in a dense moving crowd, searched over a
    # short window (depth <= 8 periods) without merging: the kernel's answer and its point
    # of no return must be those of the exhaustive reference
    cfg = run_config(sim={"episodes": 24, "max_time": 20.0}, density=0.1, obstacle_speed_max=0.5)
    rows = run_batch(cfg)
    rows = rows[rows["collision"]].head(8)
    assert len(rows) >= 5
    scenario = build_scenario(cfg.scenario, cfg.sim.max_time, cfg.robot.radius)
    chunk, trace, _ = resimulate(cfg, rows)
    settings = dict(lookback=0.5, horizon=0.3, cell_xy=1e-9, cell_theta=1e-9, max_frontier=50_000)
    out = search_chunk(cfg, scenario, chunk, trace, rows["steps"].to_numpy(), **settings)
    taus = np.linspace(0.0, cfg.sim.dt, 201)
    escapable_seen = set()
    for i, (_, row) in enumerate(rows.iterrows()):
        seq = episode_seeds(cfg, np.array([row["episode"]]))[0]
        sample = scenario.sample(np.random.default_rng(seq))
        contact = int(out[i, X.X_CONTACT])
        assert contact == row["steps"] - 1  # the contact was within the last period
        assert out[i, X.X_END] == contact + 3
        k0 = int(out[i, X.X_REFERENCE])
        assert k0 >= contact - 5
        first_ics = contact + 1
        for k in range(k0, contact + 1):
            pose = tuple(trace[i, k, [R.T_X, R.T_Y, R.T_THETA]])
            ok = reference_escapes(
                cfg,
                sample,
                scenario.bounds,
                pose,
                k,
                contact + 3,
                (-1.0, 0.0, 1.0),
                trace[i, k, R.T_U],
                taus,
            )
            if k == k0:
                assert bool(out[i, X.X_ESCAPED]) == ok
                escapable_seen.add(ok)
            if not ok:
                first_ics = k
                break
        if out[i, X.X_ESCAPED]:
            assert out[i, X.X_NO_RETURN] == first_ics
    assert escapable_seen == {True, False}  # both answers were exercised


def test_a_crowd_that_sees_the_robot_is_refused():
    cfg = validate(
        config_from_dict(
            {"scenario": {"name": "circle_crossing", "crowd_model": "orca", "robot_visible": True}}
        )
    )
    with pytest.raises(ConfigError, match="reacts to the robot"):
        classify_collisions(cfg, pd.DataFrame({"episode": [0], "collision": [True]}))


def test_a_robot_the_search_cannot_turn_is_refused():
    cfg = validate(
        config_from_dict(
            {"robot": {"model": "holonomic"}, "controller": {"name": "orca"}}
            | {"scenario": {"name": "circle_crossing"}}
        )
    )
    with pytest.raises(ConfigError, match="robot.model=holonomic .* turns a Dubins car"):
        classify_collisions(cfg, pd.DataFrame({"episode": [0], "collision": [True]}))


@pytest.mark.parametrize(
    "bad",
    [
        dict(controls=(-1.0, 2.0)),
        dict(controls=()),
        dict(cell_xy=0.0),
        dict(max_frontier=0),
        dict(horizon=-1.0),
        dict(lookback=-0.1),
    ],
)
def test_bad_search_settings_are_refused_by_name(bad):
    cfg = run_config()
    with pytest.raises(ConfigError, match=next(iter(bad))):
        search_settings(cfg, **bad)


def test_a_study_s_escape_search_searches_each_point_with_its_own_part(tmp_path):
    # crowd and groups rows hold the same config columns: only their names tell them apart
    # (a groups collision re-simulated with the crowd's part raised ReplayMismatch); VO's
    # integer keys are floats in a study beside the integrated controller's nulls (its
    # points were found in no part)
    for controller in ("integrated", "vo"):
        for scenario in ("crowd", "groups"):
            cfg = make_config(controller, scenario=scenario, density=0.1, episodes=8, max_time=20.0)
            run_point(dataclasses.replace(cfg, study_dir=str(tmp_path)), {})
    df = read_study(tmp_path)
    hits = df[df["collision"]]
    assert set(zip(hits["controller"], hits["scenario"], strict=True)) == {
        (c, s) for c in ("integrated", "vo") for s in ("crowd", "groups")
    }
    found = classify_study(tmp_path, hits, progress=False)
    assert len(found) == len(hits)
    assert found.set_index(["controller", "scenario", "episode"]).index.equals(
        hits.set_index(["controller", "scenario", "episode"]).index
    )
