"""How each controller is drawn: its registry entry's :class:`navexp.registry.PlotStyle`,
so any number of controllers get distinct, stable styles in every figure and replay."""

from __future__ import annotations

import hashlib

from navexp import registry
from navexp.registry import PlotStyle

SPARE_COLORS = (
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)
SPARE_LINESTYLES = ("-", "--", "-.", ":")
SPARE_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*")


def controller_style(name: str) -> PlotStyle:
    """The registered style of controller ``name``; for a name the registry does not know
    (a study of a controller since removed) one picked by a digest of the name, so the
    same name is always drawn alike."""
    entry = registry.CONTROLLERS.get(name)
    if entry is not None:
        return entry.style
    k = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")
    return PlotStyle(
        name,
        SPARE_COLORS[k % len(SPARE_COLORS)],
        SPARE_LINESTYLES[k // 8 % len(SPARE_LINESTYLES)],
        SPARE_MARKERS[k // 32 % len(SPARE_MARKERS)],
    )
