"""The entry points' own arguments (``episode=``, ``fps=``, ``formats=``, ``x=``, ...),
checked before any work is done or any file written: a bad one is a
:class:`~navexp.errors.ConfigError` naming the key, which the entry points turn
into one line and exit status 2."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from matplotlib.backend_bases import FigureCanvasBase
from omegaconf import ListConfig

from navexp.errors import ConfigError
from navexp.run_config import check_study_name

ANIMATION_FORMATS = ("gif", "mp4")


def whole_number(key: str, value: Any, minimum: int = 0) -> int:
    """``value`` as an int, refused unless it is a whole number in ``[minimum, 2**63)``
    (not a bool, a fraction, a list or text)."""
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value < 2**63:
        raise ConfigError(f"{key}={value!r}: must be a whole number in [{minimum}, 2**63)")
    return value


def positive_number(key: str, value: Any) -> float:
    """``value`` as a float, refused unless it is a finite number > 0."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (math.isfinite(value) and value > 0)
    ):
        raise ConfigError(f"{key}={value!r}: must be a finite number > 0")
    return float(value)


def figure_formats(key: str, value: Any, allowed: Iterable[str] | None = None) -> tuple[str, ...]:
    """``value`` as a tuple of file formats, refused unless it is a non-empty list of
    formats matplotlib can write (or of ``allowed``)."""
    allowed = tuple(FigureCanvasBase.get_supported_filetypes() if allowed is None else allowed)
    if not isinstance(value, list | tuple | ListConfig) or not value:
        raise ConfigError(f"{key}={value!r}: must be a list, e.g. {key}=[{allowed[0]}]")
    bad = [f for f in value if f not in allowed]
    if bad:
        raise ConfigError(f"{key}={list(value)!r}: {bad[0]!r} is not one of {', '.join(allowed)}")
    return tuple(value)


def column(key: str, value: Any, columns: Iterable[str], what: str) -> str:
    """``value``, refused unless it is one of ``columns`` (the message lists them)."""
    columns = list(columns)
    if value not in columns:
        raise ConfigError(f"{key}={value!r}: not {what}; one of {', '.join(map(str, columns))}")
    return value


def study_name(value: Any) -> str:
    """``study``, refused unless it is a study name (:func:`navexp.config.check_study_name`)."""
    check_study_name(value)
    return value
