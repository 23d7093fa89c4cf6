"""Every config group and every experiment composes (with debug=smoke) into a valid run."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from navexp import registry
from navexp.cli.hydra_store import CONFIG_DIR, preflight, sweep_jobs, to_config
from navexp.cli.sweep_points import compose_points
from navexp.config.integrated import IntegratedControllerConfig
from navexp.config.vo import VOControllerConfig
from navexp.errors import ConfigError
from navexp.study.store import part_key

GROUPS = {
    g: sorted(p.stem for p in (CONFIG_DIR / g).glob("*.yaml"))
    for g in ("robot", "controller", "scenario", "sensor", "sim")
}
EXPERIMENTS = sorted(p.stem for p in (CONFIG_DIR / "experiment").glob("*.yaml"))


@pytest.fixture
def composer():
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        yield lambda *o: compose("config", overrides=list(o), return_hydra_config=True)


def test_experiments_exist():
    assert {"quickstart", "density", "speed", "gains", "comparison"} <= set(EXPERIMENTS)
    assert (CONFIG_DIR / "debug" / "smoke.yaml").exists()


@pytest.mark.parametrize("group,name", [(g, n) for g, names in GROUPS.items() for n in names])
def test_every_group_option_composes(composer, group, name):
    # a controller with a robot it drives; a robot with a controller that drives it
    if group == "controller":
        partner = [f"robot={registry.CONTROLLERS[name].robots[0]}"]
    elif group == "robot":
        drivers = [c for c, e in registry.CONTROLLERS.items() if name in e.robots]
        partner = [f"controller={drivers[0]}"]
    else:
        partner = []
    cfg = composer(f"{group}={name}", "debug=smoke", *partner)
    run = to_config(cfg)
    assert run.sim.episodes == 4


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_in_smoke_mode(experiment):
    # every sweep point of the experiment, composed and validated as simulate.py -m does
    runs = preflight(["-m", f"experiment={experiment}", "debug=smoke"])
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"experiment={experiment}"], return_hydra_config=True)
    n_points = 1
    for values in OmegaConf.to_container(cfg.hydra.sweeper.params or {}).values():
        n_points *= len(str(values).split(","))
    assert len(runs) == n_points
    assert len({part_key(r) for r in runs}) == n_points  # each point its own part
    for run in runs:
        assert run.study == cfg.study
        assert run.study_dir == str(Path.cwd() / f"outputs/studies/smoke/{cfg.study}")  # apart
        assert run.sim.episodes == 4  # debug overlay wins over the experiment
    # the last point, as composing it alone gives it (preflight shares the compositions)
    jobs = sweep_jobs(cfg, [f"experiment={experiment}", "debug=smoke"])
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        alone = to_config(compose("config", overrides=jobs[-1], return_hydra_config=True))
    assert runs[-1] == alone


JOBS = [
    ["scenario.density=0.05", "scenario=groups", "controller=vo", "controller.horizon=3"],
    ["controller.gain=3", "hydra.job.chdir=true", "hydra.job.config.override_dirname.kv_sep=:"],
    ["hydra/launcher=submitit_local", "hydra.launcher.timeout_min=5", "sim.episodes=7"],
    ["sim={episodes: 9, seed: 4}", "experiment=law", "~sensor", "++hydra.job.env_set.A=1"],
    ["++sim.episodes=11", "study=x${sim.episodes}", "debug=smoke"],
    ["sensor.beams=45", "sensor.beams=46"],
    [],
]
BAD_JOBS = [
    ["controller.gian=3"],
    ["scenario=nowhere"],
    ["+sim.episodes=3"],
    ["~sim.nothing"],
    ["sim.episodes=three"],
    ["controller.gain=1,2"],  # a sweep without -m: Hydra's message says so
    ["controller.gain=range(1,3)"],
]


def test_sweep_points_compose_as_each_alone():
    # values before, after and between group choices, hydra's own keys, dicts, +, ++, ~:
    # the whole config, Hydra's node (its record of the overrides) included
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        shared = list(compose_points("config", JOBS + JOBS[::-1]))
        alone = [compose("config", overrides=job, return_hydra_config=True) for job in JOBS]
    shared = [OmegaConf.to_container(cfg) for cfg in shared]
    alone = [OmegaConf.to_container(cfg) for cfg in alone]
    assert shared[: len(JOBS)] == alone
    assert shared[len(JOBS) :] == alone[::-1]
    assert alone[1]["hydra"]["job"]["override_dirname"] == "controller.gain:3"
    assert len({str(cfg) for cfg in alone}) == len(JOBS)


@pytest.mark.parametrize("job", BAD_JOBS, ids=" ".join)
def test_a_bad_sweep_point_fails_as_alone(job):
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        with pytest.raises(Exception) as alone:
            compose("config", overrides=job, return_hydra_config=True)
        with pytest.raises(type(alone.value)) as shared:
            list(compose_points("config", [["sensor.beams=45"], job]))
    assert str(shared.value) == str(alone.value)


def test_controller_groups_have_their_schema(composer):
    assert isinstance(
        to_config(composer("controller=integrated")).controller, IntegratedControllerConfig
    )
    assert isinstance(to_config(composer("controller=vo")).controller, VOControllerConfig)


def test_misspelt_key_fails_at_compose(composer):
    with pytest.raises((ConfigCompositionException, OmegaConfBaseException)):
        composer("controller.look_ahed=3")


def test_wrong_type_fails_at_compose(composer):
    with pytest.raises((ConfigCompositionException, OmegaConfBaseException)):
        composer("robot.speed=fast")


def test_bad_value_fails_validation_naming_the_key(composer):
    with pytest.raises(ConfigError, match=r"^controller\.d_safe=0\.2: must be > robot\.radius"):
        to_config(composer("controller.d_safe=0.2"))


def test_defaults_match_the_dataclasses(composer):
    run = to_config(composer())
    assert run.controller == IntegratedControllerConfig()
    assert Path(run.study_dir) == Path.cwd() / "outputs/studies/default"
