"""Where a study's reports go and how their tables read: the ``_reports`` folder beside
its parts and Markdown tables of frames, for ``compare.py`` and ``envelope.py`` alike
(apart from :mod:`navexp.analysis.paired`, so that a command writing a report without
paired statistics does not import scipy)."""

from pathlib import Path

import numpy as np
import pandas as pd

REPORT_DIR = "_reports"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)


def report_dir(study_dir) -> Path:
    """``<study_dir>/_reports``, created."""
    out = Path(study_dir) / REPORT_DIR
    out.mkdir(parents=True, exist_ok=True)
    return out


def markdown_rows(frame: pd.DataFrame, digits: int = 4) -> str:
    """A frame as a Markdown table (floats to ``digits`` significant digits)."""

    def cell(v):
        if isinstance(v, float | np.floating):
            return f"{v:.3g}" if abs(v) < 1e-3 and v != 0 else f"{v:.{digits}g}"
        return str(v)

    head = "| " + " | ".join(frame.columns) + " |"
    rule = "|" + "---|" * len(frame.columns)
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])
