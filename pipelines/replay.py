"""Re-simulate one stored episode, check it against its row, and animate it.

    python pipelines/replay.py study=quickstart episode=267
    python pipelines/replay.py study=quickstart episode=267 controller=vo scenario.density=0.1

Run keys on the command line (controller, scenario.density, ...) pick the sweep
point; without controller= both controllers' episodes go side by side. Writes
<study_dir>/_replays/episode-N-<controllers>-<part>.gif (and .mp4 with
formats=[gif,mp4] where ffmpeg is found).
"""

import logging
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from navexp.analysis.animation import animate, formats_available, hold_frames, variant_keys
from navexp.analysis.replay import REPLAY_DIR, locate, replay
from navexp.cli.arguments import (
    ANIMATION_FORMATS,
    figure_formats,
    positive_number,
    study_name,
    whole_number,
)
from navexp.cli.hydra_store import one_line_errors, run_cli
from navexp.cli.pipeline_page import Pipeline
from navexp.cli.schemas import ReplaySchema
from navexp.errors import ConfigError
from navexp.study.store import part_key

OWN_KEYS = {"study", "study_dir", "episode", "fps", "formats"}
GROUP_CHOICES = {
    "controller": ("controller", "controller.name"),
    "scenario": ("scenario", "scenario.name"),
    "robot": ("robot.model", "robot.model"),
}
"""A config group -> the row column that holds the option chosen, and its config key."""
ONE_OPTION_GROUPS = {"sensor", "sim"}  # conf/sensor/default.yaml, conf/sim/default.yaml


def point_filter(cfg: DictConfig) -> dict:
    """The run keys given on the command line, as row columns and their values; a group's
    option names its column (``controller``, ``scenario``, ``robot.model``), and the
    groups of one option (``sensor=default``, ``sim=default``) name nothing."""
    where = {}
    for override in HydraConfig.get().overrides.task:
        key = override.split("=", 1)[0].lstrip("+~")
        if key in OWN_KEYS or key.startswith("hydra") or key in ONE_OPTION_GROUPS:
            continue
        column, config_key = GROUP_CHOICES.get(key, (key, key))
        where[column] = OmegaConf.select(cfg, config_key)
    return where


@hydra.main(config_path="../conf", config_name="replay", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    if cfg.episode is None:
        raise ConfigError("episode=N: which episode to replay (missing)")
    study_name(cfg.study)
    episode = whole_number("episode", cfg.episode)
    fps = positive_number("fps", cfg.fps)
    formats = figure_formats("formats", cfg.formats, ANIMATION_FORMATS)
    runs = locate(cfg.study_dir, episode, point_filter(cfg))
    replays = []
    variants = variant_keys([run_cfg for run_cfg, _ in runs])
    for (run_cfg, row), keys in zip(runs, variants, strict=True):
        rep = replay(run_cfg, row)
        name = run_cfg.controller.name + (f" ({', '.join(keys)})" if keys else "")
        print(
            f"navexp: {name} episode {int(row.episode)}: {row.outcome}, "
            f"{int(row.steps)} steps, min clearance {row.min_clearance:.3f} m (re-simulated: "
            "identical to the stored row)"
        )
        replays.append(rep)
    names = "-".join(r.cfg.controller.name for r in replays)
    stem = f"episode-{episode}-{names}-{part_key(replays[0].cfg)[:8]}"
    frames = max(len(r.robot) for r in replays) + hold_frames(fps)
    usable = formats_available(formats)
    for fmt in sorted(set(formats) - set(usable)):
        print(f"navexp: {fmt} skipped: ffmpeg not found")
    for fmt in usable:
        path = Path(cfg.study_dir) / REPLAY_DIR / f"{stem}.{fmt}"
        with tqdm(total=frames, desc=f"frames ({fmt})", unit="frame", delay=2.0) as bar:
            animate(replays, path, fps, bar.update)
        print(f"navexp: wrote {path}")


logging.getLogger("matplotlib").setLevel(logging.WARNING)  # its INFO lines are not ours

if __name__ == "__main__":
    sys.exit(run_cli(main, pipeline=Pipeline(__doc__, "replay", ReplaySchema)))
