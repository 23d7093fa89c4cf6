"""What a hostile user found about inputs (issue "Nothing counted twice, nothing stale, no
traceback"): entry points' own arguments, data files, pre-flight, extreme values,
foreign files, the Python API. Each test failed on the code before the fix; pre-flight
and the entry points' checks are called in-process."""

import dataclasses
import importlib.util
import json
import resource
import shutil
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig

from navexp import run_batch, run_batch_with_traces
from navexp.analysis.replay import locate
from navexp.cli.hydra_store import CONFIG_DIR, check_writable
from navexp.config.groups import SimConfig
from navexp.config.integrated import IntegratedControllerConfig
from navexp.config.scenarios import CrossingScenarioConfig, PedestrianScenarioConfig, ScenarioConfig
from navexp.errors import ConfigError, StudyError
from navexp.run_config import Config, validate
from navexp.sim.scenario import build_scenario
from navexp.study.atomic_files import replace_atomically, write_parquet_atomic
from navexp.study.store import part_key, part_path, read_metadata, read_study
from navexp.study.sweep_point import run_point
from tests.helpers.configs import make_config
from tests.helpers.pipelines import ROOT, run_cli, smoke_sweep
from tests.helpers.points import PEDESTRIANS, point, refused

# 6, 10. the entry points check their own arguments before any work or file


def entry(script: str, config_name: str, overrides: list[str], capsys):
    """Run ``pipelines/<script>``'s task on a composed config (as Hydra does); the exit
    status and stderr."""
    spec = importlib.util.spec_from_file_location(script, ROOT / "pipelines" / f"{script}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        cfg = compose(config_name, overrides=overrides, return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    try:
        with pytest.raises(SystemExit) as ended:
            module.main(cfg)
    finally:
        HydraConfig.instance().cfg = None
        GlobalHydra.instance().clear()
    return ended.value.code, capsys.readouterr().err


@pytest.fixture(scope="module")
def replayable(tmp_path_factory):
    study, _ = smoke_sweep(tmp_path_factory.mktemp("replayable"))
    return study


BAD_ARGUMENTS = [
    ("replay", ["episode=abc"], "episode='abc': must be a whole number"),
    ("replay", ["episode=[1,2]"], "episode=[1, 2]: must be a whole number"),
    ("replay", ["episode=1000000000000000000000"], "must be a whole number in [0, 2**63)"),
    ("replay", ["episode=1.5"], "episode=1.5: must be a whole number"),
    ("replay", ["episode=true"], "episode=True: must be a whole number"),
    ("replay", ["episode=1", "fps=0"], "fps=0.0: must be a finite number > 0"),
    ("replay", ["episode=1", "fps=-5"], "fps=-5.0: must be a finite number > 0"),
    ("replay", ["episode=1", "formats=[bmpx]"], "'bmpx' is not one of gif, mp4"),
    ("plot", ["formats=[bmpx]"], "formats=['bmpx']: 'bmpx' is not one of"),
    ("plot", ["formats=png"], "formats='png': must be a list, e.g. formats=["),
    ("compare", ["formats=[bmpx]"], "'bmpx' is not one of"),
    ("compare", ["x=nosuch"], "x='nosuch': not a column that tells the study's sweep points"),
    ("envelope", ["escape_seed=abc"], "escape_seed='abc': must be a whole number"),
    ("envelope", ["escape_search=-1"], "escape_search=-1: must be a whole number"),
    ("plot", ["study=../../escaped"], "study='../../escaped': must be a name of letters"),
]


@pytest.mark.parametrize("script,overrides,message", BAD_ARGUMENTS)
def test_entry_points_refuse_bad_arguments_before_writing(
    replayable, capsys, script, overrides, message
):
    before = sorted(p.relative_to(replayable) for p in replayable.rglob("*"))
    code, err = entry(script, script, [*overrides, f"study_dir={replayable}"], capsys)
    assert code == 2 and err.startswith("navexp: error: ") and message in err, err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.relative_to(replayable) for p in replayable.rglob("*")) == before


def test_a_failed_write_leaves_the_previous_file(tmp_path):
    good = tmp_path / "episode.gif"
    good.write_bytes(b"a good animation")

    def broken(tmp):
        tmp.write_bytes(b"half")
        raise ValueError("writer failed")

    with pytest.raises(ValueError, match="writer failed"):
        replace_atomically(good, broken, tmp_path / ".episode.tmp.gif")
    assert good.read_bytes() == b"a good animation"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode.gif"]


def test_a_write_the_disk_refuses_is_one_line_and_leaves_the_previous_part(tmp_path):
    part = tmp_path / "part-x.parquet"
    part.write_bytes(b"the part before")
    table = pa.table({"x": np.arange(200_000, dtype=np.float64)})  # 1.6 MB
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, limit[1]))  # as a full disk does
    try:
        with pytest.raises(
            StudyError, match=r"part-x.parquet cannot be written \(File too large\)"
        ):
            write_parquet_atomic(table, part)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, limit)
    assert part.read_bytes() == b"the part before"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part-x.parquet"]


# 7, 11. data files: edited after a run, relative with hydra.job.chdir


def pedestrian_point(tmp_path, data):
    cfg = Config(
        scenario=PedestrianScenarioConfig(data_file=str(data), min_recording_left=5.0),
        sim=SimConfig(episodes=4, max_time=10.0, progress=False),
        study_dir=str(tmp_path / "study"),
    )
    return validate(cfg)


def test_readers_and_replay_leave_out_a_part_whose_data_changed(tmp_path):
    data = tmp_path / "zara.txt"
    shutil.copy(PEDESTRIANS, data)
    cfg = pedestrian_point(tmp_path, data)
    run_point(cfg)
    assert len(read_study(cfg.study_dir)) == 4
    data.write_text(data.read_text().replace("\n", " \n", 1))  # same scene, other bytes
    with pytest.warns(UserWarning, match=rf"stale part\(s\) left out: .*{data} changed"):
        with pytest.raises(StudyError, match="no current part"):
            read_study(cfg.study_dir)
    with pytest.raises(StudyError, match=rf"^episode=1: part-\w+.parquet is stale: {data} changed"):
        locate(cfg.study_dir, 1)


def test_a_relative_data_file_means_the_launch_folder_with_chdir(tmp_path):
    shutil.copy(PEDESTRIANS, tmp_path / "zara.txt")
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "pipelines" / "simulate.py"),
            "debug=smoke",
            "scenario=pedestrians",
            "scenario.data_file=zara.txt",
            "hydra.job.chdir=true",
            "study_dir=study",
            "hydra.run.dir=run",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    (part,) = (tmp_path / "study").glob("part-*.parquet")
    stored = json.loads(read_metadata(part)["navexp.run_config"])
    assert stored["scenario"]["data_file"] == str(tmp_path / "zara.txt")


# 8, 9, 12, 13, 15, 17. pre-flight: sizes, steps, the key blamed, extremes, names, folders

PREFLIGHT_REFUSALS = [
    (
        ["scenario.crowd_model=orca", "scenario.orca_max_neighbors=10000000000"],
        r"^scenario.orca_max_neighbors=10000000000: ORCA's buffers need about",
    ),
    (
        ["controller=vo", "controller.candidates=100000000000"],
        r"^controller.candidates=100000000000: the candidate headings need about",
    ),
    (["sensor.beams=10000000000"], r"^sensor.beams=10000000000: the scans need about"),
    (
        ["controller=vo", "scenario.walls=corridor", "controller.wall_disc_radius=1e-9"],
        r"^controller.wall_disc_radius=1e-09: 4.8e\+10 discs along the walls need about",
    ),
    (
        ["scenario.length=1e7", "sim.trace_episodes=0"],
        r"^scenario.density=0.05, scenario.length=10000000.0, "
        r"scenario.width=16.0: crowds of up to 8000000 discs need about",
    ),
    (["sim.max_time=1e30"], r"^sim.max_time=1e\+30: must be <= 1e\+09 periods of sim.dt"),
    (["sim.dt=1e-20"], r"^sim.max_time=10.0: must be <= 1e\+09 periods of sim.dt \(1e-20\)"),
    (
        ["scenario=square_crossing", "scenario.square_width=0.01"],  # one human fits, not two
        r"^scenario.humans=5: no room .* with scenario.square_width=0.01 \(by area at most 1 fit",
    ),
    (
        ["scenario=circle_crossing", "scenario.circle_radius=0.01", "scenario.start_noise=0"],
        r"^scenario.circle_radius=0.01: no room for one human",
    ),
    (
        ["scenario=pedestrians", "scenario.min_distance=100", "scenario.max_distance=200"],
        r"^scenario.min_distance=100.0: no start and target 100.0-200.0 m apart",
    ),
    (
        ["scenario.radius_min=1e-200", "scenario.density=1e5", "sim.trace_episodes=0"],
        r"^scenario.density=100000.0, "
        r"scenario.length=20.0, scenario.width=16.0: crowds of up to 32000000 discs need about",
    ),
    (["hydra.launcher.n_jobs=0"], r"^hydra.launcher.n_jobs=0: must be a whole number of jobs"),
    (
        ["scenario.crowd_model=social_force", "scenario.sf_relaxation_time=1e-300"],
        r"^scenario.sf_relaxation_time=1e-300: must be >= 1e-06",
    ),
    (
        ["scenario.crowd_model=social_force", "scenario.sf_social_factor=1e300"],
        r"^scenario.sf_social_factor=1e\+300: must be <= 1e\+06",
    ),
    (
        [
            "scenario.crowd_model=social_force",
            "scenario.walls=corridor",
            "scenario.sf_obstacle_sigma=1e-9",
        ],
        r"^scenario.sf_obstacle_sigma=1e-09: must be >= ",
    ),
    (["study="], r"^study='': must be a name of letters"),
    (["study=../../escaped"], r"^study='../../escaped': must be a name"),
]


@pytest.mark.parametrize("argv,match", PREFLIGHT_REFUSALS, ids=lambda v: str(v)[:60])
def test_preflight_refuses_naming_the_key(tmp_path, argv, match):
    refused(["-m", "debug=smoke", *argv], tmp_path, match)


def test_the_memory_estimate_counts_one_chunk_of_the_episodes_asked():
    cfg = dataclasses.replace(make_config(episodes=2), sim=SimConfig(episodes=2, chunk_size=10**12))
    run_batch(cfg)  # refused before as if it needed 10**12 episodes' inputs


def test_extreme_finite_values_run_or_are_refused_without_a_traceback(tmp_path):
    tiny = validate(
        Config(
            scenario=ScenarioConfig(radius_min=1e-200, density=0.01),
            sim=SimConfig(episodes=2, max_time=5.0, progress=False),
        )
    )
    assert len(run_batch(tiny)) == 2  # discs of 1e-200 m: ZeroDivisionError before
    far = tmp_path / "far.txt"
    far.write_text("".join(f"{f * 10} 1 {1e155 + f} 2.0\n" for f in range(50)))
    with pytest.raises(ConfigError, match=r"far.txt:1: position \(1e\+155, 2.0\) lies beyond"):
        build_scenario(PedestrianScenarioConfig(data_file=str(far)), 10.0, 0.25)
    proc = run_cli("simulate.py", "--help", env={"NUMBA_NUM_THREADS": "0"}, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "navexp: error: NUMBA_NUM_THREADS='0': must be a positive "
        "integer (numba's thread count; unset it for one thread per "
        "core, or set sim.threads)"
    )


def test_a_study_folder_is_proven_writable(tmp_path):
    with pytest.raises(ConfigError, match=r"^study_dir='/proc/x': /proc is not writable"):
        check_writable("/proc/x")  # os.access says yes to root here
    check_writable(str(tmp_path / "new" / "study"))
    assert list(tmp_path.iterdir()) == []  # the probe file is gone


# 14. social force within its bounds stays finite


@pytest.mark.slow
def test_social_force_at_its_extreme_allowed_values_stays_finite():
    keys = ScenarioConfig(
        crowd_model="social_force",
        walls="corridor",
        density=0.1,
        sf_relaxation_time=1e-6,
        sf_social_factor=1e6,
        sf_lambda_importance=1e6,
        sf_obstacle_factor=1e6,
        sf_obstacle_sigma=0.5 / 500,
    )
    cfg = validate(
        Config(
            scenario=keys,
            sim=SimConfig(episodes=8, max_time=10.0, trace_episodes=8, progress=False),
        )
    )
    result = run_batch_with_traces(cfg)
    moved = result.obstacle_trace.groupby("obstacle")[["x", "y"]].agg(np.ptp)
    assert np.isfinite(result.obstacle_trace[["x", "y", "vx", "vy"]].dropna().to_numpy()).all()
    assert (moved.max(axis=1) > 0.1).mean() > 0.5  # the crowd moves, it is not frozen


# 16. files that are not navexp parts


def test_foreign_and_junk_part_files_are_named(tmp_path):
    cfg = point(tmp_path, trace_episodes=1)
    run_point(cfg)
    study = tmp_path / "study"
    trace = next((study / "_traces").glob("robot-*.parquet"))
    foreign = study / "part-0000000000000000.parquet"
    shutil.copy(trace, foreign)
    with pytest.raises(StudyError, match=rf"{foreign}: not a navexp part"):
        read_study(study)
    foreign.write_bytes(b"PAR1 junk")
    with pytest.raises(StudyError, match=rf"{foreign}: cannot be read as Parquet .* move it out"):
        read_study(study)
    foreign.unlink()
    table = pq.read_table(part_path(cfg))
    pq.write_table(table.drop_columns(["steps"]), part_path(cfg))  # a navexp part, damaged
    with pytest.raises(
        StudyError,
        match=r"damaged \(its columns are not this navexp's schema\); "
        "rerun its sweep",
    ):
        read_study(study)


# 19. the Python API checks what the shell checks


@pytest.mark.parametrize(
    "cfg,match",
    [
        (
            Config(scenario=CrossingScenarioConfig(name="crowd")),
            r"^scenario.name='crowd': must be the name of a ScenarioConfig",
        ),
        (
            Config(controller=IntegratedControllerConfig(name="vo")),
            r"^controller.name='vo': must be the name of a VOControllerConfig",
        ),
        (
            Config(sim=SimConfig(stop_on_collision="no")),
            r"^sim.stop_on_collision='no': must be true or false",
        ),
        (
            Config(controller=IntegratedControllerConfig(orbit_escape=2)),
            r"^controller.orbit_escape=2: must be true or false",
        ),
        (
            Config(scenario=PedestrianScenarioConfig(data_file="")),
            r"^scenario.data_file='': must be a file's path",
        ),
        (Config(study="../x"), r"^study='../x': must be a name"),
    ],
)
def test_the_python_api_refuses_what_the_shell_refuses(cfg, match):
    with pytest.raises(ConfigError, match=match):
        run_batch(cfg)


def test_the_canonical_gain_is_one_part_from_python_too():
    cfg = make_config()
    ten = dataclasses.replace(cfg, controller=IntegratedControllerConfig(gain=10.0))
    other = dataclasses.replace(cfg, controller=IntegratedControllerConfig(gain=5.0))
    assert part_key(ten) == part_key(cfg) != part_key(other)
