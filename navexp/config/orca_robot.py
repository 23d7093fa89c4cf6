"""Keys of CrowdNav's ORCA robot policy (kernel: :mod:`navexp.kernels.controllers.orca_robot`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from navexp.config.rules import ConfigGroup, bounds, require
from navexp.config.scenarios import ORCA_GOAL_APPROACHES


@dataclass(frozen=True)
class OrcaControllerConfig(ConfigGroup):
    """The robot as an ORCA agent among the humans it sees (CrowdNav's ``policy/orca.py``);
    defaults are CrowdNav's."""

    name: str = "orca"
    d_safe: float = 0.5  # m, the distance unsafe_time counts under (CrowdNav: radius + 0.2)
    neighbor_dist: float = 10.0  # m, humans considered within this
    max_neighbors: int = 10  # at most this many, nearest first
    time_horizon: float = 5.0  # s, horizon of the avoidance half-planes
    safety_space: float = 0.0  # m, added to every radius it sees, its own included
    radius_buffer: float = 0.01  # m, added too (CrowdNav hard-codes 0.01)
    goal_approach: str = "crowdnav"  # preferred velocity near the goal: crowdnav | one_period

    def check(self, run: Any) -> None:
        bounds("controller", self, neighbor_dist="> 0", max_neighbors=">= 1")
        bounds("controller", self, time_horizon="> 0", safety_space=">= 0", radius_buffer=">= 0")
        approaches = ORCA_GOAL_APPROACHES
        require(
            self.goal_approach in approaches,
            "controller.goal_approach",
            self.goal_approach,
            f"one of {approaches}",
        )
        walls = getattr(run.scenario, "walls", "none")
        require(
            walls == "none",
            "scenario.walls",
            walls,
            "none with controller=orca (RVO2's static obstacles are not modelled)",
        )

    def memory_terms(self, run: Any) -> list[tuple[float, str, str]]:
        """Bytes of the workspace each running episode allocates: the half-planes."""
        key = f"controller.max_neighbors={self.max_neighbors}"
        return [(80.0 * (self.max_neighbors + 1), key, "the ORCA half-planes")]
