"""The config groups every run has whatever its plugins: robot, sensor, sim."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from navexp.config.rules import ConfigGroup, bounds, require

TIMEOUT_RULES = ("limit", "crowdnav")
"""When an episode times out: ``limit``, after the checks of the sample at ``max_time``;
``crowdnav``, CrowdNav's, at the first sample at or after ``max_time - 1 s`` (its
``global_time >= time_limit - 1``, checked before the collision and the goal of the
period that begins there): the events of every earlier period count."""
COLLISION_RULES = ("exact", "crowdnav")
"""How contacts and arrivals are found: ``exact``, navexp's, the first contact between
samples of the robot's exact path against the crowd's true motion, and an arrival
where the path enters the target; ``crowdnav``, CrowdNav's (its ``CrowdSim.step``):
each period, each human moving on with its velocity at the sample against the
robot's straight move to its next position, a collision where their closest
distance is less than the sum of the radii, and an arrival only where a sample lies
in the target (no check at the samples, so an overlap a period leaves is found in
the next; walls are not checked)."""
MAX_STEPS = 10**9
"""The most periods an episode may have (``sim.max_time / sim.dt``): 3 years at 0.1 s."""


@dataclass(frozen=True)
class RobotConfig(ConfigGroup):
    """The robot: ``model`` names its robot model in the registry (``dubins``: the Dubins
    car ``x' = V cos(theta)``, ``y' = V sin(theta)``, ``theta' = u``, ``|u| <= U_max``;
    ``holonomic``: CrowdNav's, a velocity ``|v| <= V``)."""

    model: str = "dubins"  # robot model: dubins | holonomic
    speed: float = 1.0  # V, m/s: the Dubins car's constant speed, a holonomic one's top speed
    max_turn_rate: float = 1.0  # U_max, rad/s, bound on |u| (dubins only)
    radius: float = 0.25  # m, body radius: d(t) <= radius is a collision

    def check(self, run: Any) -> None:
        bounds("robot", self, speed="> 0", max_turn_rate="> 0", radius=">= 0")


@dataclass(frozen=True)
class SensorConfig(ConfigGroup):
    """2-D range scanner: ``beams`` rays evenly spread over ``fov``, exact ranges up to ``range``."""

    beams: int = 360  # K, beams evenly spread over the field of view
    range: float = 5.0  # R_s, m, maximum range
    fov: float = 2.0 * math.pi  # rad, field of view centred on the heading
    noise_std: float = 0.0  # m, Gaussian range noise
    dropout: float = 0.0  # probability that a beam returns nothing (range R_s)

    def check(self, run: Any) -> None:
        bounds("sensor", self, beams=">= 1", range="> 0", noise_std=">= 0")
        require(0 < self.fov <= 2 * math.pi + 1e-12, "sensor.fov", self.fov, "in (0, 2 pi]")
        require(0 <= self.dropout < 1, "sensor.dropout", self.dropout, "in [0, 1)")


@dataclass(frozen=True)
class SimConfig(ConfigGroup):
    """Episodes, time and execution."""

    dt: float = 0.1  # delta, s, sampling period
    max_time: float = 100.0  # s
    episodes: int = 100  # episodes of this sweep point
    seed: int = 0  # root seed; episode i uses a seed derived from (seed, i)
    stop_on_collision: bool = True  # end an episode at its first contact (false: run on)
    timeout_rule: str = "limit"  # limit: at max_time | crowdnav: at max_time - 1 s
    collision_rule: str = "exact"  # exact: between samples | crowdnav: CrowdNav's check
    trace_episodes: int = 0  # per-step traces of the first N episodes
    chunk_size: int = 256  # episodes per kernel call (bounds memory)
    threads: int = 0  # numba threads; 0 means all cores / jobs
    overwrite: bool = False  # recompute parts that exist
    progress: bool = True  # show a progress bar

    def check(self, run: Any) -> None:
        bounds("sim", self, dt="> 0", episodes=">= 1", trace_episodes=">= 0", chunk_size=">= 1")
        require(self.max_time >= self.dt, "sim.max_time", self.max_time, f">= sim.dt ({self.dt})")
        periods = self.max_time / self.dt
        require(
            periods <= MAX_STEPS,
            "sim.max_time",
            self.max_time,
            f"<= {MAX_STEPS:.0e} periods of sim.dt ({self.dt}): {periods:.3g} asked",
        )
        require(0 <= self.seed < 2**63, "sim.seed", self.seed, "in [0, 2**63)")
        rules = TIMEOUT_RULES
        require(
            self.timeout_rule in rules, "sim.timeout_rule", self.timeout_rule, f"one of {rules}"
        )
        rules = COLLISION_RULES
        require(
            self.collision_rule in rules,
            "sim.collision_rule",
            self.collision_rule,
            f"one of {rules}",
        )
        require(
            self.timeout_rule != "crowdnav" or self.max_time - 1.0 >= self.dt,
            "sim.max_time",
            self.max_time,
            f">= 1 s + sim.dt ({self.dt}) with sim.timeout_rule=crowdnav",
        )
        bounds("sim", self, threads=">= 0")
