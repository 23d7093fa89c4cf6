"""Keys of the velocity-obstacle baseline (kernel:
:mod:`navexp.kernels.controllers.velocity_obstacle`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from navexp.config.rules import ConfigGroup, bounds, require

SHAPES = ("enclosing", "members")
"""How a group of discs is given to VO (kernel codes in this order)."""


@dataclass(frozen=True)
class VOControllerConfig(ConfigGroup):
    """The velocity-obstacle baseline (Fiorini & Shiller 1998)."""

    name: str = "vo"
    d_safe: float = 0.5  # m, safety distance added to each obstacle radius
    horizon: float = 5.0  # tau, s, collision horizon
    candidates: int = 21  # M, headings reachable in one period
    shape: str = "enclosing"  # groups as one enclosing circle | their member discs
    velocity_noise_std: float = 0.0  # m/s, Gaussian noise on obstacle velocities
    wall_disc_radius: float = 0.25  # d_wall, m, walls are sampled into discs

    def check(self, run: Any) -> None:
        bounds("controller", self, horizon="> 0", candidates=">= 2")
        require(self.shape in SHAPES, "controller.shape", self.shape, f"one of {SHAPES}")
        bounds("controller", self, velocity_noise_std=">= 0", wall_disc_radius="> 0")

    def memory_terms(self, run: Any) -> list[tuple[float, str, str]]:
        """Bytes of the workspace each running episode allocates: the candidates (the
        obstacle discs are counted with the crowd): each one's distance to the target
        direction, whether it was tried, its velocity and the heading it is of, its
        first colliding disc and the time to it."""
        key = f"controller.candidates={self.candidates}"
        return [(49.0 * self.candidates, key, "the candidate headings")]
