"""The safety envelope of an integrated-controller study (navexp.envelope).

    python pipelines/envelope.py study=law_envelope

Rows of `scenario` (crowd) with the default orbit escape. Writes
<study_dir>/_reports/envelope.csv and .md, the figure `envelope` under
<study_dir>/_figures/, and prints the points inside the envelope.
"""

import sys

import hydra
from omegaconf import DictConfig

from navexp.envelope import envelope_figure, envelope_table
from navexp.errors import ConfigError
from navexp.figures import save_figures
from navexp.hydra_store import one_line_errors, run_cli
from navexp.paired import markdown_rows, report_dir
from navexp.store import read_study


@hydra.main(config_path="../conf", config_name="envelope", version_base="1.3")
@one_line_errors
def main(cfg: DictConfig) -> None:
    df = read_study(cfg.study_dir)
    df = df[df["scenario"] == cfg.scenario]
    if "controller.orbit_escape" in df and df["controller.orbit_escape"].nunique() > 1:
        df = df[df["controller.orbit_escape"]]  # the default; the law study sweeps both
    if df.empty:
        raise ConfigError(f"scenario={cfg.scenario!r}: no rows of it in {cfg.study_dir}")
    table = envelope_table(df)
    out = report_dir(cfg.study_dir)
    table.to_csv(out / "envelope.csv", index=False)
    (out / "envelope.md").write_text(markdown_rows(table) + "\n")
    inside = table[table["inside"]]
    print(f"{len(inside)} of {len(table)} points inside the envelope (95% upper bound < 1e-3):")
    print(markdown_rows(inside))
    paths = save_figures({"envelope": envelope_figure(table, cfg.by)}, cfg.study_dir,
                         tuple(cfg.formats))  # fmt: skip
    for path in [out / "envelope.csv", out / "envelope.md", *paths]:
        print(f"navexp: wrote {path}")


if __name__ == "__main__":
    sys.exit(run_cli(main))
