"""The safety envelope of an integrated-controller study (navexp.analysis.envelope).

    python pipelines/envelope.py study=law [escape_search=100] [escape_seed=0]

Rows of `controller_name` (integrated) in `scenario` (crowd) with the default orbit escape. Up to `escape_search`
collisions of each point (a seeded sample; all where there are fewer) are searched
for an escape (navexp.analysis.avoidability; 0: none). Writes <study_dir>/_reports/envelope.csv
and .md, escapes.csv (one row per searched collision), the figure `envelope` under
<study_dir>/_figures/, and prints the points inside the envelope.
"""

import sys

import hydra
from omegaconf import DictConfig

from navexp.analysis.avoidability import classify_study
from navexp.analysis.envelope import envelope_figure, envelope_keys, envelope_table, with_axes
from navexp.analysis.figures import save_figures
from navexp.analysis.reports import markdown_rows, report_dir
from navexp.cli.arguments import column, figure_formats, study_name, whole_number
from navexp.cli.hydra_store import one_line_errors, run_cli
from navexp.cli.pipeline_page import Pipeline
from navexp.errors import ConfigError
from navexp.study.store import read_study


@hydra.main(config_path="../conf", config_name="envelope", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    study_name(cfg.study)
    formats = figure_formats("formats", cfg.formats)
    whole_number("escape_search", cfg.escape_search)
    whole_number("escape_seed", cfg.escape_seed)
    df = read_study(cfg.study_dir)
    controller = column(
        "controller_name",
        cfg.controller_name,
        df["controller"].unique(),
        "a controller of the study",
    )
    scenario = column(
        "scenario_name", cfg.scenario_name, df["scenario"].unique(), "a scenario of the study"
    )
    df = df[(df["scenario"] == scenario) & (df["controller"] == controller)]
    if "controller.orbit_escape" in df and df["controller.orbit_escape"].nunique() > 1:
        df = df[df["controller.orbit_escape"]]  # the default; the law study sweeps both
    if df.empty:
        raise ConfigError(
            f"scenario_name={scenario!r}: no rows of it with controller "
            f"{controller} in {cfg.study_dir}"
        )
    if (df["robot.model"] != "dubins").any():
        raise ConfigError(
            f"controller_name={controller}: it drives robot.model="
            f"{df['robot.model'].iloc[0]}; the envelope is over a Dubins car's speed ratio "
            "and turning radius"
        )
    out = report_dir(cfg.study_dir)
    escapes = None
    if cfg.escape_search > 0:
        keys = envelope_keys(with_axes(df))
        hits = with_axes(df[df["collision"]]).sample(frac=1.0, random_state=cfg.escape_seed)
        sample = hits.groupby(keys, dropna=False).head(cfg.escape_search)  # seeded, per point
        escapes = classify_study(
            cfg.study_dir, sample.drop(columns=["speed_ratio", "turning_radius"])
        )
        escapes.to_csv(out / "escapes.csv", index=False)
        split = "".join(f", {n} {c}" for c, n in escapes["escape_class"].value_counts().items())
        print(f"escape search: {len(escapes)} collisions{split}")
    table = envelope_table(df, escapes)
    table.to_csv(out / "envelope.csv", index=False)
    (out / "envelope.md").write_text(markdown_rows(table) + "\n")
    inside = table[table["inside"]]
    print(f"{len(inside)} of {len(table)} points inside the envelope (95% upper bound < 1e-3):")
    print(markdown_rows(inside))
    paths = save_figures({"envelope": envelope_figure(table, cfg.by)}, cfg.study_dir, formats)
    written = [out / "envelope.csv", out / "envelope.md", *paths]
    for path in written + ([out / "escapes.csv"] if escapes is not None else []):
        print(f"navexp: wrote {path}")


if __name__ == "__main__":
    sys.exit(run_cli(main, pipeline=Pipeline(__doc__, "envelope")))
