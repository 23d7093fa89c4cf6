"""Keys of the integrated-representation controller (kernel:
:mod:`navexp.kernels.controllers.integrated`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from navexp.config.rules import ConfigGroup, bounds, require

FALLBACKS = ("longest_range", "turn")
"""What the robot does when no heading is free (kernel codes in this order)."""
HEADING_RULES = ("nearest", "keep_side", "reachable")
"""Which free heading it takes when the target is blocked (kernel codes in this order)."""


@dataclass(frozen=True)
class IntegratedControllerConfig(ConfigGroup):
    """The integrated-representation controller (Savkin & Wang 2014)."""

    name: str = "integrated"
    d_safe: float = 0.5  # m, safety distance
    look_ahead: float = 3.0  # C, m, length of the straight look-ahead segment
    gain: float | None = None  # k, 1/s, turn-law gain; None means 1 / sim.dt
    fallback: str = "longest_range"  # when nothing is free: longest_range | turn
    orbit_escape: bool = True  # go straight while the free target is inside the turning circle
    heading_rule: str = "reachable"  # step 3, target blocked: reachable | nearest | keep_side

    def check(self, run: Any) -> None:
        rng = run.sensor.range
        bounds("controller", self, look_ahead="> 0")
        require(
            self.look_ahead <= rng,
            "controller.look_ahead",
            self.look_ahead,
            f"<= sensor.range ({rng})",
        )
        require(self.gain is None or self.gain > 0, "controller.gain", self.gain, "> 0 or null")
        require(
            self.fallback in FALLBACKS, "controller.fallback", self.fallback, f"one of {FALLBACKS}"
        )
        require(
            self.heading_rule in HEADING_RULES,
            "controller.heading_rule",
            self.heading_rule,
            f"one of {HEADING_RULES}",
        )

    def canonical(self, run: Any) -> IntegratedControllerConfig:
        """A gain equal to its default in effect (``1 / sim.dt``) is the default (null)."""
        if self.gain is not None and self.gain == 1.0 / run.sim.dt:
            return dataclasses.replace(self, gain=None)
        return self

    def gain_in_effect(self, run: Any) -> float:
        """The turn-law gain k, 1/s: ``gain``, or ``1 / sim.dt`` when unset."""
        return 1.0 / run.sim.dt if self.gain is None else float(self.gain)

    def in_effect(self, run: Any) -> dict[str, Any]:
        """The gain is recorded as the gain in effect."""
        return {"gain": self.gain_in_effect(run)}
