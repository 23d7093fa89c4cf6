"""Benchmark the episode kernels: robot-steps/s by controller, obstacles, beams, threads.

    python pipelines/benchmark.py                       # full table (a few minutes)
    python pipelines/benchmark.py obstacles=[50] beams=[360] study_episodes=1000
    python pipelines/benchmark.py out=/tmp/bench.json
    python pipelines/benchmark.py crowd_only=true     # reactive crowds vs pyrvo, PySocialForce
    python pipelines/benchmark.py stages_only=true    # where a robot step's time goes
    python pipelines/benchmark.py end_to_end_only=true  # 1 million episodes, stage by stage

Prints a table and writes JSON records to out. Numbers only: nothing is asserted.
"""

import json
import sys
from pathlib import Path

import hydra
import numba
from omegaconf import DictConfig

from navexp import registry
from navexp.bench import benchmark as B
from navexp.bench import crowd_benchmark as CB
from navexp.bench.end_to_end import end_to_end
from navexp.bench.stages import stage_records
from navexp.cli.hydra_store import one_line_errors, run_cli
from navexp.cli.pipeline_page import Pipeline


def _cell(value) -> str:
    """A table cell: a count or a speed to the unit, a ratio (below 100) to 2 decimals."""
    if isinstance(value, float):
        return f"{value:,.2f}" if abs(value) < 100 else f"{value:,.0f}"
    return str(value)


def print_table(rows, keys):
    widths = [max(len(k), *(len(_cell(r[k])) for r in rows)) for k in keys]
    print("  ".join(k.rjust(w) for k, w in zip(keys, widths, strict=True)))
    for r in rows:
        print("  ".join(_cell(r[k]).rjust(w) for k, w in zip(keys, widths, strict=True)))


def crowd_table(cfg: DictConfig) -> list[dict]:
    """The ``crowd`` records (1 thread), printed as two tables."""
    print("reactive crowds alone, 1 thread, circle crossing (agent-steps/s):")
    records = CB.crowd_records(list(cfg.crowd_agents), progress=lambda r: None)
    models = [r for r in records if "model" in r]
    for r in models:
        ref = r["reference_agent_steps_per_s"]
        r["speedup"] = r["navexp_agent_steps_per_s"] / ref if ref else float("nan")
    print_table(
        models,
        ["model", "agents", "reference", "navexp_agent_steps_per_s", "reference_agent_steps_per_s"],
    )
    print("\nrobot-steps/s among 5 ORCA humans (circle crossing), 1 thread:")
    print_table([r for r in records if "controller" in r], ["controller", "robot_steps_per_s"])
    for r in records:
        if "floor" in r:
            print(
                f"  the floor (a controller that observes nothing and turns toward the target,"
                f" {r['floor']}): {r['robot_steps_per_s']:,.0f}"
            )
    return records


def write(out: Path, records: dict) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(records, indent=2))
    print(f"\nwrote {out}")


def stages_table(cfg: DictConfig) -> list[dict]:
    """The ``stages`` records (1 thread), printed as one table."""
    print("\nwhere a robot step's time goes, 1 thread (us per step; each stage run twice in a")
    print("variant of the kernel, its extra time is the stage's):")
    records = stage_records(list(cfg.controllers), cfg.episodes, cfg.max_time)
    keys = ["controller", "scenario", "step_us", "place_us", "observe_us", "decide_us"]
    keys += ["react_us", "contact_us", "bookkeeping_us"]
    for r in records:
        cells = [f"{r[k]:.2f}" if isinstance(r[k], float) else str(r[k]) for k in keys]
        print("  " + "  ".join(cells))
    return records


def end_to_end_table(cfg: DictConfig) -> list[dict]:
    """The ``end_to_end`` record: one study point through the pipeline, every core."""
    e = cfg.end_to_end
    print(f"\nend to end: {e.episodes:,} episodes, {e.controller}, {e.obstacles} obstacles,")
    print(f"{numba.config.NUMBA_NUM_THREADS} threads, compiling excluded (seconds):")
    record = end_to_end(e.controller, e.obstacles, e.episodes)
    for key in ("sample_s", "kernel_s", "rows_s", "write_s", "total_s"):
        print(f"  {key[:-2]:>7}: {record[key]:8.1f}")
    print(
        f"  {record['episodes_per_s']:,.0f} episodes/s, peak memory {record['peak_rss_mb']:,.0f} MB"
    )
    return [record]


@hydra.main(config_path="../conf", config_name="benchmark", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    for controller in cfg.controllers:
        registry.controller(controller)  # an unknown one is refused, never another measured
    if cfg.crowd_only:
        write(Path(cfg.out), {"crowd": crowd_table(cfg)})
        return
    if cfg.stages_only:
        write(Path(cfg.out), {"stages": stages_table(cfg)})
        return
    if cfg.end_to_end_only:
        write(Path(cfg.out), {"end_to_end": end_to_end_table(cfg)})
        return
    cold, warm, apart = B.compile_times(cfg.controllers)
    compile_s = {c: cold[c]["first_call_s"] - warm[c]["first_call_s"] for c in cfg.controllers}
    print(
        "compile (an empty kernel cache of each controller's own) vs load (that cache warm), "
        "first call in a fresh process:"
    )
    for c in cfg.controllers:
        print(
            f"  {c}: cold {cold[c]['first_call_s']:.1f} s (its episode function "
            f"{cold[c]['episode_s']:.1f} s, the loop {cold[c]['loop_s']:.1f} s, sampling "
            f"{cold[c]['sampling_s']:.1f} s), warm {warm[c]['first_call_s']:.2f} s, "
            f"warm cache hits {warm[c]['cache_hits']}, compiled {warm[c]['cache_misses']}"
        )
        how = "compiled ahead" if apart[c]["compiled_apart"] else "one core: not compiled apart"
        print(f"  {c}: as simulate.py compiles it ({how}), cold {apart[c]['first_call_s']:.1f} s")
    all_threads = numba.config.NUMBA_NUM_THREADS
    rows = []
    for c in cfg.controllers:
        for n in cfg.obstacles:
            for k in cfg.beams:
                counts = tuple(sorted({1, all_threads}))
                for r in B.throughput(c, n, k, counts, cfg.episodes, cfg.max_time):
                    rows.append({**r, "compile_s": compile_s[c]})
    print(f"\nkernel throughput ({cfg.episodes} episodes of up to {cfg.max_time:g} s, crowd):")
    print_table(
        rows,
        [
            "controller",
            "obstacles",
            "beams",
            "threads",
            "steps_per_s",
            "steps_per_s_per_thread",
            "scaling",
            "episodes_per_s",
        ],
    )
    print("\nplain-NumPy reference vs numba (1 thread):")
    ratios = []
    for c in cfg.controllers:
        if registry.controller(c).reference is None:
            print(f"  {c}: no plain-NumPy reference of its law (its check is in the tests)")
            continue
        ref = B.numpy_reference_speed(c, 50, 360, cfg.numpy_episodes)
        fast = B.throughput(c, 50, 360, (1,), cfg.episodes, cfg.max_time)[0]
        ratios.append(
            {
                **ref,
                "numba_steps_per_s": fast["steps_per_s"],
                "ratio": fast["steps_per_s"] / ref["steps_per_s"],
            }
        )
        print(
            f"  {c}: numpy {ref['steps_per_s']:,.0f} steps/s, numba {fast['steps_per_s']:,.0f}: "
            f"{ratios[-1]['ratio']:,.0f}x"
        )
    print(
        f"\nstudy point: {cfg.study_episodes} episodes, {cfg.study_obstacles} obstacles, 100 s max, {all_threads} threads:"
    )
    studies = [B.study_point(c, cfg.study_obstacles, cfg.study_episodes) for c in cfg.controllers]
    for s in studies:
        print(
            f"  {s['controller']}: {s['wall_s']:.1f} s, peak memory {s['peak_rss_mb']:.0f} MB"
            f" ({s['library_floor_mb']:.0f} MB of it the libraries' floor)"
        )
    print()
    crowd = crowd_table(cfg)
    stages = stages_table(cfg)
    write(
        Path(cfg.out),
        {
            "throughput": rows,
            "numpy_reference": ratios,
            "study": studies,
            "compile": {"cold": cold, "warm": warm, "apart": apart},
            "crowd": crowd,
            "stages": stages,
        },
    )


if __name__ == "__main__":
    sys.exit(run_cli(main, pipeline=Pipeline(__doc__, "benchmark")))
