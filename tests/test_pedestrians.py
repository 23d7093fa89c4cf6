"""Recorded pedestrians: loading both layouts, clear errors, exact replay, episodes."""

import dataclasses
import math

import numpy as np
import pytest

from navexp import run_batch
from navexp.config.scenarios import DATASET_FILES, PedestrianScenarioConfig
from navexp.errors import ConfigError
from navexp.kernels import records as R
from navexp.kernels.crowds.replay import replay_tracks
from navexp.registry import CONTROLLERS
from navexp.scenarios.pedestrians import FRAME_DT, PedestrianDataError, dataset_path, load_recording
from navexp.sim.chunk import episode_seeds
from navexp.sim.scenario import build_scenario, scenario_of
from tests.helpers.configs import make_config


def write(tmp_path, text, name="scene.txt"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_both_layouts_load_ints_or_floats(tmp_path):
    four = write(tmp_path, "0.0 1.0 1.5 2.0\n10.0 1.0 2.0 2.0\n10.0 2.0 5.0 5.0\n", "four.txt")
    six = write(tmp_path, "0 1 1.5 2.0 1.25 0\n10 1 2.0 2.0 1.25 0\n10 2 5.0 5.0 0 0\n", "six.txt")
    for path in (four, six):
        rec = load_recording(path)
        assert rec.ids.tolist() == [1, 2]
        assert rec.frames.tolist() == [0, 10]
        assert rec.x[0, 0] == 1.5 and np.isnan(rec.x[0, 1]) and rec.y[1, 1] == 5.0
        assert rec.duration == pytest.approx(FRAME_DT)


@pytest.mark.parametrize("name", sorted(DATASET_FILES))
def test_shipped_scenes_load(name):
    rec = load_recording(str(dataset_path(name)))
    assert rec.x.shape[1] > 100
    assert np.isfinite(rec.x).any(axis=0).all()  # every pedestrian recorded somewhere


@pytest.mark.parametrize(
    "text,line,what",
    [
        ("0 1 1.0 2.0\n10 1 1.0\n", 2, "expected 4 or 6 columns"),
        ("0 1 1.0 2.0\n10 1 1.0 2.0 0 0\n", 2, "6 columns, earlier lines have 4"),
        ("0 1 1.0 2.0\n\n10 1 x 2.0\n", 3, "not a number"),
        ("0.5 1 1.0 2.0\n", 1, "frame '0.5' is not a whole number"),
        ("0 1 1.0 2.0\n0 1 3.0 2.0\n", 2, "appears twice in frame 0"),
        ("0 1 nan 2.0\n", 1, "non-finite"),
    ],
)
def test_malformed_file_names_file_and_line(tmp_path, text, line, what):
    path = write(tmp_path, text, f"bad{line}.txt")
    with pytest.raises(PedestrianDataError, match=f"{path}:{line}: .*{what}"):
        load_recording(path)


def replay(rec, t):
    n = rec.x.shape[1]
    ox, oy, ovx, ovy, orad = (np.empty(n) for _ in range(5))
    replay_tracks(t, FRAME_DT, rec.x, rec.y, np.arange(n), n, 0.25, ox, oy, ovx, ovy, orad)
    return ox, oy, ovx, ovy, orad


def test_replay_equals_recording_at_frames_and_velocity_is_finite_difference():
    rec = load_recording(str(dataset_path("zara1")))
    for f in range(0, rec.x.shape[0] - 1, 37):
        ox, oy, ovx, ovy, orad = replay(rec, f * FRAME_DT)
        present = ~np.isnan(rec.x[f])
        np.testing.assert_array_equal(ox[present], rec.x[f, present])
        np.testing.assert_array_equal(oy[present], rec.y[f, present])
        assert (orad[~present] == 0).all() and (orad[present] == 0.25).all()
        both = present & ~np.isnan(rec.x[f + 1])
        np.testing.assert_allclose(ovx[both], (rec.x[f + 1, both] - rec.x[f, both]) / FRAME_DT)
        np.testing.assert_allclose(ovy[both], (rec.y[f + 1, both] - rec.y[f, both]) / FRAME_DT)
        # halfway: the midpoint of the two frames
        mx, my, *_ = replay(rec, (f + 0.5) * FRAME_DT)
        np.testing.assert_allclose(mx[both], 0.5 * (rec.x[f, both] + rec.x[f + 1, both]))
        assert np.isnan(mx[present & np.isnan(rec.x[f + 1])]).all()  # gone after its last frame


def ped_config(controller, dataset="zara2", episodes=20):
    cfg = make_config(controller, episodes=episodes, max_time=30.0)
    return dataclasses.replace(cfg, scenario=PedestrianScenarioConfig(dataset=dataset))


@pytest.mark.parametrize("dataset", ["eth", "hotel", "univ"])
def test_episodes_cross_the_scene_from_clear_starts(dataset):
    cfg = ped_config("integrated", dataset)
    scenario = build_scenario(cfg.scenario, 30.0, 0.25)
    for seq in episode_seeds(cfg, np.arange(20)):
        s = scenario.sample(np.random.default_rng(seq))
        start, target = s.pose[:2], s.pose[3:]
        assert 8.0 <= np.hypot(*(target - start)) <= 15.0
        assert s.pose[2] == pytest.approx(math.atan2(*(target - start)[::-1]))
        xy = scenario.positions_at(s.t0)
        ok = ~np.isnan(xy[:, 0])
        assert (np.hypot(*(xy[ok] - start).T) - 0.25 >= 0.5).all()
        # start and target on opposite sides across the main flow
        w = np.array([start, target]) @ scenario.across
        lo, hi = scenario.w_range
        assert min(w) <= lo + 0.15 * (hi - lo) + 1e-9 and max(w) >= hi - 0.15 * (hi - lo) - 1e-9


def test_same_seed_same_episode_for_both_controllers():
    a, b = ped_config("integrated"), ped_config("vo")
    sa = scenario_of(a).sample(np.random.default_rng(episode_seeds(a, [3])[0]))
    sb = scenario_of(b).sample(np.random.default_rng(episode_seeds(b, [3])[0]))
    np.testing.assert_array_equal(sa.pose, sb.pose)
    assert sa.t0 == sb.t0
    np.testing.assert_array_equal(sa.disc_group, sb.disc_group)


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_pedestrian_batch_runs(controller):
    df = run_batch(ped_config(controller, episodes=12))
    assert len(df) == 12 and (df[["success", "collision", "timeout"]].sum(axis=1) == 1).all()
    assert set(df.scenario) == {"pedestrians"} and set(df["scenario.dataset"]) == {"zara2"}


def test_data_file_points_at_any_recording(tmp_path):
    rows = [
        f"{f} 1 {0.01 * f:.3f} {0.002 * f:.3f}\n{f} 2 {20 - 0.01 * f:.3f} 10.0\n"
        for f in range(0, 2000, 10)
    ]
    path = write(tmp_path, "".join(rows))
    cfg = dataclasses.replace(ped_config("vo"), scenario=PedestrianScenarioConfig(data_file=path))
    df = run_batch(cfg)
    assert set(df["scenario.data_file"]) == {path}


@pytest.mark.parametrize(
    "name,mean,peak",
    [
        ("eth", 6.2, 27),
        ("hotel", 5.6, 18),
        ("zara1", 5.8, 20),
        ("zara2", 9.1, 18),
        ("univ", 49.1, 75),
    ],
)
def test_recordings_match_the_published_crowd_sizes(name, mean, peak):
    # pedestrians per annotated frame, as the data README (navexp/data/pedestrians) states
    # them, and every annotation of the file in the tables (counted from its raw lines)
    raw = np.loadtxt(dataset_path(name), usecols=(0, 1))
    _, per_raw_frame = np.unique(raw[:, 0], return_counts=True)
    rec = load_recording(str(dataset_path(name)))
    assert (~np.isnan(rec.x)).sum() == len(raw)
    assert per_raw_frame.max() == peak
    per_frame = (~np.isnan(rec.x)).sum(axis=1)
    assert per_frame[per_frame > 0].mean() == pytest.approx(mean, abs=0.05)
    assert per_frame.max() == peak


def test_frame_step_gaps_that_are_not_whole_steps_keep_tracks_contiguous(tmp_path):
    # a 395-frame gap (not a multiple of 6), as in biwi_eth.txt
    rows = [f"{f} 1 {f * 0.01:.2f} 0\n" for f in (0, 6, 12)] + [
        f"{f} 2 {f * 0.01:.2f} 1\n" for f in (407, 413, 419)
    ]
    rec = load_recording(write(tmp_path, "".join(rows)))
    assert rec.x.shape[0] == 71  # 12/6 = 2 rows, a gap, then 407/6 = 67.8 -> rows 68..70
    assert np.isfinite(rec.x[68:71, 1]).all() and np.isfinite(rec.x[0:3, 0]).all()


def test_episodes_never_outlive_their_recording(tmp_path):
    # past the end the scene is empty and success easy: every episode fits in the recording
    cfg = PedestrianScenarioConfig(dataset="univ")
    scenario = build_scenario(cfg, 100.0, 0.25)
    rng = np.random.default_rng(5)
    starts = [scenario.sample(rng).t0 for _ in range(200)]
    assert max(starts) + 100.0 <= scenario.recording.duration
    assert max(starts) > 0.5 * (scenario.recording.duration - 100.0)  # the window is used
    short = tmp_path / "short.txt"
    short.write_text(
        "".join(
            f"{f * 10} {p} {p + f * 0.1:.2f} {p * 2.0:.2f}\n" for f in range(100) for p in range(3)
        )
    )
    with pytest.raises(ConfigError, match=r"^sim.max_time=100.0: episodes would outlive"):
        build_scenario(PedestrianScenarioConfig(data_file=str(short)), 100.0, 0.25)


def test_a_huge_frame_gap_is_refused_before_allocating(tmp_path):
    data = tmp_path / "gap.txt"
    data.write_text("0 1 0.0 0.0\n10 1 0.1 0.0\n100000000000 2 1.0 1.0\n")
    with pytest.raises(ConfigError, match=r"gap.txt:3: frame 100000000000 comes .* GB"):
        load_recording(str(data))


def test_no_start_blames_the_rule_that_refused_every_draw(tmp_path):
    data = tmp_path / "small.txt"  # a 2 m scene: no start and target 8-15 m apart
    data.write_text(
        "".join(
            f"{f * 10} {p} {p * 0.5 + f * 0.01:.2f} {p * 0.3:.2f}\n"
            for f in range(400)
            for p in range(4)
        )
    )
    scenario = build_scenario(PedestrianScenarioConfig(data_file=str(data)), 10.0, 0.25)
    with pytest.raises(
        ConfigError,
        match=r"^scenario.min_distance=8.0: no start and target "
        r"8.0-15.0 m apart across the scene .*spans about",
    ):
        scenario.sample(np.random.default_rng(0))
    crowded = PedestrianScenarioConfig(data_file=str(data), min_distance=0.1, start_clearance=50)
    with pytest.raises(
        ConfigError,
        match=r"^scenario.start_clearance=50.0: found no start .*"
        r"scenario.data_file='.*small.txt'",
    ):
        build_scenario(crowded, 10.0, 0.25).sample(np.random.default_rng(0))


def test_reactive_pedestrians_enter_when_recorded_and_walk_to_where_they_left(tmp_path):
    rows = []
    for f in range(0, 2000, 10):  # frames 0.4 s apart
        rows.append(f"{f} 1 {0.01 * f:.3f} 0.0\n")  # along +x at 0.25 m/s, all along
        if 500 <= f <= 1500:
            rows.append(f"{f} 2 5.0 {0.02 * (f - 500):.3f}\n")  # frames 500-1500, 0.5 m/s
    cfg = PedestrianScenarioConfig(data_file=write(tmp_path, "".join(rows)), crowd_model="orca")
    scenario = build_scenario(cfg, 30.0, 0.25)
    agents = scenario.agents_from(np.array([0, 1]), t0=4.0)
    # pedestrian 1 is recorded at t0 = 4 s (frame 100): starts there at once, as it walked
    assert agents[0, [R.G_X, R.G_Y, R.G_VX, R.G_VY]] == pytest.approx([1.0, 0.0, 0.25, 0.0])
    assert agents[0, R.G_ENTER] == 0.0
    assert agents[0, [R.G_GOAL_X, R.G_GOAL_Y, R.G_SPEED]] == pytest.approx([19.9, 0.0, 0.25])
    # pedestrian 2 first appears at 20 s: 16 s into the episode, where it was recorded
    assert agents[1, R.G_ENTER] == pytest.approx(16.0)
    assert agents[1, [R.G_X, R.G_Y, R.G_VX, R.G_VY]] == pytest.approx([5.0, 0.0, 0.0, 0.5])
    assert agents[1, [R.G_GOAL_X, R.G_GOAL_Y, R.G_SPEED]] == pytest.approx([5.0, 20.0, 0.5])
    assert np.all(agents[:, R.G_RADIUS] == cfg.pedestrian_radius)
