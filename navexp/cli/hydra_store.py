"""Hydra glue (with :mod:`navexp.cli.sweep_points`, the only modules that import hydra):
schemas in the ConfigStore, the config-to-dataclass bridge, the pre-flight sweeper and
the command-line wrapper.

Every config group's node is a schema made from its dataclass in the registry
of :mod:`navexp.config`, so an unknown key or a wrong type fails at compose
time, and adding a controller or scenario adds its schema here by itself.

Pre-flight (:func:`preflight`), before Hydra starts: the command line is read by
Hydra's own argument parser, the sweep expanded by Hydra's override parser and
basic sweeper (``hydra.sweeper.params`` first, then the command line), and
every job's config composed as Hydra's compose API composes it
(:func:`navexp.cli.sweep_points.compose_points`); each is validated and its
first episode sampled, and the announcement says how many points are already
complete; for ``simulate.py``, the kernels of a single run or of a local sweep's points
are then compiled ahead (:func:`navexp.sim.kernel_warmup.compile_ahead`).
(Hydra callbacks cannot stop a run: Hydra turns their exceptions into
warnings; a custom sweeper would have to live in the ``hydra_plugins`` package.) :func:`run_cli` runs an entry point so
that a configuration error (Hydra's or navexp's) ends in one line
``navexp: error: ...`` and exit status 2, before anything is written; any other
error keeps its traceback.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import logging
import os
import re
import sys
import tempfile
import typing
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra._internal.utils import get_args_parser
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from navexp import registry
from navexp import run_config as C
from navexp.cli.error_lines import error_line
from navexp.cli.help_page import CONFIG_DIR, help_page
from navexp.cli.pipeline_page import Pipeline, pipeline_help_page, pipeline_keys
from navexp.cli.schemas import ReplaySchema, RunSchema, _mutable
from navexp.cli.sweep_points import compose_points
from navexp.errors import ConfigError
from navexp.kernels.jit import check_kernel_cache
from navexp.sim.chunk import episode_seeds
from navexp.sim.interrupt import terminate_as_interrupt
from navexp.sim.kernel_warmup import compile_ahead
from navexp.sim.memory_plan import check_memory
from navexp.sim.orphan_watch import lead_sweep
from navexp.sim.scenario import scenario_of
from navexp.study.store import part_fingerprint, part_key, part_state, traces_complete

EXIT_BAD_CONFIG = 2
EXIT_INTERRUPTED = 130  # as a shell reports a command ended by Ctrl-C
EXIT_WORKER_DIED = 1
WORKER_EXIT_CODES = re.compile(r"exit codes of the workers are (\{[^}]*\})")
"""joblib's words for the workers' exit codes in its ``TerminatedWorkerError``."""
CONFIG_ERRORS = (HydraException, OmegaConfBaseException, ConfigError)
"""What counts as bad input: a one-line error and exit 2, not a traceback."""


def register_configs() -> None:
    """Store the schemas: ``config_schema`` and ``schema/<group>/<name>``.

    A conf file extends its schema with ``/schema/<group>/<name>@_here_``; the
    schemas live outside the selectable groups so Hydra never offers them as options.
    """
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=RunSchema)
    cs.store(name="replay_schema", node=ReplaySchema)
    for group in ("robot", "sensor", "sim"):
        cs.store(group=f"schema/{group}", name="default", node=_mutable(C.GROUP_CLASSES[group][0]))
    for group, entries in (("controller", registry.CONTROLLERS), ("scenario", registry.SCENARIOS)):
        for name, entry in entries.items():
            cs.store(group=f"schema/{group}", name=name, node=_mutable(entry.config, name=name))


def resolved_dict(cfg: DictConfig) -> dict:
    """The resolved config as plain data, without Hydra's own node (not copied: a
    sweep's preflight resolves every point)."""
    app = OmegaConf.masked_copy(cfg, [key for key in cfg if key != "hydra"])
    return OmegaConf.to_container(app, resolve=True)


def launch_dir() -> Path:
    """The folder the command was started in (Hydra's jobs may run elsewhere)."""
    try:
        return Path(HydraConfig.get().runtime.cwd)
    except ValueError:  # no Hydra job: pre-flight, compose API, tests
        return Path.cwd()


def to_config(cfg: DictConfig) -> C.Config:
    """A validated :class:`navexp.run_config.Config` from a composed Hydra config.

    A relative ``study_dir`` or ``scenario.data_file`` is taken from the folder the
    command started in, so that ``hydra.job.chdir=true`` or a cluster job writes the
    same parts from the same data.
    """
    run = C.validate(C.config_from_dict(resolved_dict(cfg)))
    here = launch_dir()
    data_file = getattr(run.scenario, "data_file", None)
    if data_file:
        scenario = dataclasses.replace(run.scenario, data_file=str(here / data_file))
        run = dataclasses.replace(run, scenario=scenario)
    return dataclasses.replace(run, study_dir=str(here / run.study_dir))


def check_writable(study_dir: str) -> None:
    """Raise :class:`ConfigError` unless parts can be written under ``study_dir``: a file is
    created and removed in its deepest existing folder (``os.access`` says yes to root
    on read-only filesystems and on ``/proc``)."""
    folder = Path(study_dir)
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        raise ConfigError(f"study_dir={study_dir!r}: {existing} is not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".navexp-writable-"):
            pass
    except OSError as err:
        raise ConfigError(
            f"study_dir={study_dir!r}: {existing} is not writable ({err.strerror or err})"
        ) from None


def check_feasible(cfg: C.Config) -> None:
    """What would fail in a job, found before any starts: the study folder, the memory a
    run needs, a crowd too dense to place (the first episode is sampled)."""
    check_kernel_cache()
    check_writable(cfg.study_dir)
    scenario = scenario_of(cfg)
    check_memory(cfg, scenario)
    scenario.sample(np.random.default_rng(episode_seeds(cfg, np.arange(1))[0]))


def check_launcher(launcher: DictConfig) -> None:
    """Raise :class:`ConfigError` for a joblib ``n_jobs`` that joblib would refuse later."""
    n_jobs = launcher.get("n_jobs", 1) if "joblib" in str(launcher.get("_target_", "")) else 1
    if n_jobs is not None and (
        isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs == 0
    ):
        raise ConfigError(
            f"hydra.launcher.n_jobs={n_jobs!r}: must be a whole number of jobs, "
            "not 0 (-1: one per core)"
        )


def same_points_once(configs: list[C.Config], jobs: list[list[str]]) -> list[C.Config]:
    """The configs with each part once; says which jobs name the same part (a value equal
    to its default in effect, as ``controller.gain=10`` at ``sim.dt=0.1``). Their jobs
    still start, and the later ones skip the part the first computed (its lock)."""
    first: dict[str, int] = {}
    for i, run in enumerate(configs):
        j = first.setdefault(part_key(run), i)
        if j != i:
            print(
                f"navexp: sweep points '{' '.join(jobs[j])}' and '{' '.join(jobs[i])}' are "
                "the same point (one part): it is computed once",
                flush=True,
            )
    return [configs[i] for i in sorted(first.values())]


def point_status(cfg: C.Config) -> str:
    """``complete`` (skipped) or what running ``cfg``'s point will do (see ``part_state``)."""
    if cfg.sim.overwrite:
        return "missing"
    fingerprint = part_fingerprint(cfg)
    state = part_state(cfg, fingerprint)[0]
    return "traces" if state == "complete" and not traces_complete(cfg, fingerprint) else state


def announce(statuses: list[str]) -> None:
    """Say how many sweep points are complete (skipped), and what the others need, from
    their :func:`point_status`."""
    counts = collections.Counter(statuses)
    done = counts["complete"]
    details = [
        f"{counts[k]} {label}"
        for k, label in (
            ("short", "to extend"),
            ("stale", "stale"),
            ("damaged", "damaged"),
            ("traces", "to trace"),
        )
        if counts[k]
    ]
    extra = f" ({', '.join(details)})" if details else ""
    print(
        f"navexp: {len(statuses)} sweep point(s): {done} complete, skipped; "
        f"{len(statuses) - done} to run{extra}",
        flush=True,
    )


def is_multirun() -> bool:
    """Whether the running Hydra job is one of a multirun."""
    mode = HydraConfig.get().mode
    return mode is not None and mode.name == "MULTIRUN"


def sweep_jobs(config: DictConfig, overrides: list[str]) -> list[list[str]]:
    """The overrides of every job of a multirun, as Hydra's basic sweeper expands them
    (the primary ``config``'s ``hydra.sweeper.params`` first, then ``overrides``)."""
    params = config.hydra.sweeper.get("params") or {}
    lines = [f"{k}={v}" for k, v in params.items()] + list(overrides)
    parsed = OverridesParser.create().parse_overrides(lines)
    return [list(job) for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]


def preflight(
    argv: list[str], config_dir: Path = CONFIG_DIR, compile_first: bool = False
) -> list[C.Config] | None:
    """Compose and validate every sweep point of a command line; announce them.

    Parameters
    ----------
    argv : list of str
        The command line after the script (Hydra's flags and overrides).
    config_dir : Path
        The entry point's config folder (``--config-dir`` and ``--config-path`` win).
    compile_first : bool
        Compile the kernels of a single run's or a local sweep's points to run before
        its jobs start, apart from their sampling and several at a time
        (:func:`navexp.sim.kernel_warmup.compile_ahead`); not for a sweep on a cluster,
        whose nodes compile for their own processors.

    Returns
    -------
    list of Config, or None
        The points' configs; None for Hydra's informational flags (``--help``,
        ``--cfg``, ``--info``, ...), which Hydra answers itself.

    Raises
    ------
    ConfigError, HydraException, OmegaConfBaseException
        On the first bad point (:func:`run_cli` makes it one line and exit 2).
    """
    args = get_args_parser().parse_args(argv)
    folder = Path(args.config_dir or args.config_path or config_dir).resolve()
    if args.help:
        print(help_page(folder), end="")
        raise SystemExit(0)
    if args.multirun and (args.cfg or args.info):
        flag = "--cfg" if args.cfg else "--info"
        raise ConfigError(
            f"-m with {flag}: Hydra shows one point's config, not a sweep's; drop -m "
            f"(e.g. simulate.py experiment=quickstart {flag} {args.cfg or args.info or ''})"
        )
    if args.hydra_help or args.cfg or args.info or args.shell_completion:
        return None
    name = args.config_name or "config"
    parser = OverridesParser.create()
    fixed = [
        o.input_line for o in parser.parse_overrides(args.overrides) if not o.is_sweep_override()
    ]
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(folder), version_base="1.3"):
            if args.multirun:
                head = compose(name, overrides=fixed, return_hydra_config=True)
                check_launcher(head.hydra.launcher)
                jobs = sweep_jobs(head, args.overrides)
                on_cluster = "slurm" in str(head.hydra.launcher.get("_target_", "")).lower()
            else:
                jobs = [args.overrides]
            configs = [to_config(cfg) for cfg in compose_points(name, jobs)]
    finally:
        GlobalHydra.instance().clear()
    for run in configs:
        check_feasible(run)
    configs = same_points_once(configs, jobs)
    if args.multirun and on_cluster:
        folders = sorted({run.study_dir for run in configs})
        print(
            f"navexp: study_dir {', '.join(folders)}: every SLURM node must see it (a shared "
            "filesystem); relative paths mean the folder this command started in",
            flush=True,
        )
    statuses = [point_status(run) for run in configs]
    announce(statuses)
    if compile_first and not (args.multirun and on_cluster):
        to_run = [run for run, s in zip(configs, statuses, strict=True) if s != "complete"]
        compile_ahead(to_run, say=lambda text: print(text, flush=True))
    return configs


class _SacctNoise(logging.Filter):
    """Drops submitit's warning that ``sacct`` failed: on a cluster without job accounting
    (like ``tests/slurm/start-cluster.sh``'s) it comes every few seconds and is harmless,
    submitit then reads job states from the jobs' own files."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "Bypassing sacct error" not in record.getMessage()


logging.getLogger("submitit").addFilter(_SacctNoise())


def one_line_errors(task: typing.Callable[..., Any]) -> typing.Callable[..., Any]:
    """Wrap a single-run task function: a configuration error ends it with one line and
    exit 2 (raised as ``SystemExit``, which Hydra does not report as a failed job)."""

    @functools.wraps(task)
    def wrapped(*args: Any, **kwargs: Any) -> Any:
        try:
            return task(*args, **kwargs)
        except CONFIG_ERRORS as err:
            print(f"navexp: error: {error_line(err)}", file=sys.stderr)
            raise SystemExit(EXIT_BAD_CONFIG) from None

    return wrapped


def run_cli(
    main: typing.Callable[[], Any],
    check: typing.Callable[[], Any] | None = None,
    pipeline: Pipeline | None = None,
) -> int:
    """Run a ``@hydra.main`` entry point; a configuration error becomes one line and exit 2.

    ``check`` (e.g. :func:`preflight` of ``sys.argv``) runs first. An analysis
    ``pipeline`` answers ``--help`` with its own page
    (:func:`navexp.cli.pipeline_page.pipeline_help_page`), and a key its config does not
    have with the closest ones it has. Hydra is asked
    to raise its errors (``HYDRA_FULL_ERROR=1``) instead of printing them, so that
    this function can tell bad input from a bug: any other error keeps its traceback.
    SIGTERM and SIGHUP are taken as Ctrl-C (:func:`navexp.sim.interrupt.terminate_as_interrupt`):
    a sweep's workers are stopped and the command ends with one line and exit 130. A
    worker that dies (the out-of-memory killer, a crash) ends the sweep with one line
    naming its exit code, and exit 1.
    """
    if pipeline is not None and {"--help", "-h"} & set(sys.argv[1:]):
        print(pipeline_help_page(pipeline), end="")
        return 0
    os.environ["HYDRA_FULL_ERROR"] = "1"
    terminate_as_interrupt()
    lead_sweep()  # its workers end with it, also if it is killed outright
    try:
        if check is not None:
            check()
        main()
    except CONFIG_ERRORS as err:
        known = None if pipeline is None else [k.name for k in pipeline_keys(pipeline)]
        print(f"navexp: error: {error_line(err, known)}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    except KeyboardInterrupt as err:
        why = f" ({err})" if str(err) else ""
        print(
            f"navexp: interrupted{why}: complete parts are kept, nothing is half-written; "
            "run the same command again to finish what is missing",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except BrokenProcessPool as err:  # joblib's TerminatedWorkerError among them
        print(f"navexp: error: {worker_died_line(err)}", file=sys.stderr)
        return EXIT_WORKER_DIED
    return 0


def worker_died_line(err: BrokenProcessPool) -> str:
    """One line for a sweep whose worker process died (killed, or crashed), with the exit
    codes joblib names."""
    codes = WORKER_EXIT_CODES.search(str(err))
    how = f" ({codes.group(1)})" if codes else ""
    return (
        f"a worker process of the sweep died{how}, so the sweep stopped (SIGKILL is what "
        "the out-of-memory killer sends): complete parts are kept, nothing is half-written; "
        "run the same command again to finish what is missing"
    )


register_configs()
