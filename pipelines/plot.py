"""Figures of a study from its Parquet parts and traces.

    python pipelines/plot.py study=quickstart
    python pipelines/plot.py study=comparison x=scenario.obstacle_speed_max

Writes PNG and PDF under <study_dir>/_figures/.
"""

import sys

import hydra
from omegaconf import DictConfig

from navexp.analysis.figures import make_figures
from navexp.cli.arguments import figure_formats, study_name
from navexp.cli.hydra_store import one_line_errors, run_cli
from navexp.cli.pipeline_page import Pipeline


@hydra.main(config_path="../conf", config_name="plot", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    study_name(cfg.study)
    formats = figure_formats("formats", cfg.formats)
    for path in make_figures(cfg.study_dir, x=cfg.x, formats=formats):
        print(f"navexp: wrote {path}")


if __name__ == "__main__":
    sys.exit(run_cli(main, pipeline=Pipeline(__doc__, "plot")))
