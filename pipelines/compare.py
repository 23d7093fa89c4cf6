"""Paired comparison of the controllers of a study on the same episodes.

    python pipelines/compare.py study=quickstart
    python pipelines/compare.py study=crowdnav baseline=integrated
    python pipelines/compare.py study=law by=controller.heading_rule baseline=nearest

Writes <study_dir>/_reports/paired.csv and paired.md (paired-<by>.* for another
`by`), the figure `paired` under
<study_dir>/_figures/, and prints the table (statistics: navexp.analysis.paired).
"""

import sys

import hydra
from omegaconf import DictConfig
from tqdm import tqdm

from navexp.analysis.comparison_figure import paired_figure
from navexp.analysis.figures import save_figures
from navexp.analysis.paired import markdown, paired_table, point_columns
from navexp.analysis.reports import report_dir
from navexp.cli.arguments import column, figure_formats, study_name
from navexp.cli.hydra_store import one_line_errors, run_cli
from navexp.cli.pipeline_page import Pipeline
from navexp.errors import StudyError
from navexp.study.store import read_study


@hydra.main(config_path="../conf", config_name="compare", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    study_name(cfg.study)
    formats = figure_formats("formats", cfg.formats)
    df = read_study(cfg.study_dir)
    keys = point_columns(df, cfg.by)
    swept = [c for c in keys if c != "scenario"]
    x = column(
        "x",
        cfg.x or (swept[0] if swept else "scenario"),
        keys,
        "a column that tells the study's sweep points apart",
    )
    points = df.groupby(keys, dropna=False).ngroups
    with tqdm(total=points, desc="paired points", unit="point", delay=2.0) as bar:
        table, unpaired = paired_table(df, cfg.baseline, progress=bar.update, by=cfg.by)
    if table.empty:
        raise StudyError(
            f"{cfg.study_dir}: no sweep point holds {cfg.baseline} and another {cfg.by} on the "
            f"same episodes, so nothing is paired ({len(unpaired)} left without a partner)"
        )
    out = report_dir(cfg.study_dir)
    name = "paired" if cfg.by == "controller" else f"paired-{cfg.by}"
    table.to_csv(out / f"{name}.csv", index=False)
    text = markdown(table, unpaired)
    (out / f"{name}.md").write_text(text)
    print(text)
    figure = paired_figure(table, x, cfg.by)
    paths = save_figures({name: figure}, cfg.study_dir, formats)
    for path in [out / f"{name}.csv", out / f"{name}.md", *paths]:
        print(f"navexp: wrote {path}")


if __name__ == "__main__":
    sys.exit(run_cli(main, pipeline=Pipeline(__doc__, "compare")))
