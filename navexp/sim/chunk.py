"""The inputs of a chunk of episodes: each episode's seeds, from ``(sim.seed, scenario,
episode)`` only, and its scene, padded into the kernel's blocks.

An episode's generator is ``default_rng(SeedSequence([sim.seed, scenario_key],
spawn_key=(e,)))`` (:func:`episode_seeds`, the reference); :func:`episode_streams`
computes the same generators' PCG64 streams for a whole chunk in one kernel call.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from typing import NamedTuple

import numpy as np

from navexp.config.scenarios import NOT_IN_SEEDS
from navexp.kernels import records as R
from navexp.kernels.pcg64 import set_stream
from navexp.kernels.seed_sequence import run_entropy, spawned_streams
from navexp.run_config import Config
from navexp.scenarios import EpisodeSample, Scenario
from navexp.scenarios.walls import wall_disc_spacing, wall_discs


def scenario_key(cfg: Config) -> int:
    """A stable 63-bit number from the scenario parameters (part of every episode seed).

    The crowd-model keys are left out: every crowd model of a scenario starts from the
    same states (common random numbers across crowd models too)."""
    keys = {k: v for k, v in asdict(cfg.scenario).items() if k not in NOT_IN_SEEDS}
    text = json.dumps(keys, sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little") >> 1


def episode_seeds(cfg: Config, episodes: np.ndarray) -> list[np.random.SeedSequence]:
    """One ``SeedSequence`` per episode from ``(sim.seed, scenario, episode)`` only."""
    key = scenario_key(cfg)
    return [np.random.SeedSequence([cfg.sim.seed, key], spawn_key=(int(i),)) for i in episodes]


def kernel_seed(seq: np.random.SeedSequence) -> int:
    """The episode's 63-bit seed for in-kernel noise (also the ``seed`` column)."""
    return int(seq.generate_state(1, np.uint64)[0] >> np.uint64(1))


def episode_streams(cfg: Config, episodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What :func:`episode_seeds` and :func:`kernel_seed` give, computed in one kernel call:
    each episode's PCG64 stream (``default_rng(seq)``, as ``pcg64.stream_of`` words,
    shape (E, 4)) and its kernel seed (E,)."""
    entropy = run_entropy([cfg.sim.seed, scenario_key(cfg)])
    # a writable copy: a read-only array (a stored column) is another type to numba,
    # which would compile the kernel once more for it
    streams, first = spawned_streams(entropy, np.array(episodes, dtype=np.int64))
    return streams, (first >> np.uint64(1)).astype(np.int64)


class Chunk(NamedTuple):
    """The kernel inputs of a chunk of episodes."""

    seeds: np.ndarray  # (E,) int64, the episodes' kernel seeds
    poses: np.ndarray  # (E, N_POSE) start and target
    crowd: R.CrowdInputs
    redraws: np.ndarray  # (E,) int64, scenes drawn again before each episode's


def stack_samples(samples: list[EpisodeSample], cfg: Config, scenario: Scenario) -> R.CrowdInputs:
    """Pad the episodes' variable-size arrays into (E, max, ...) blocks for the kernel."""
    spacing = wall_disc_spacing(cfg.controller)
    wdiscs = [wall_discs(s.walls, spacing) for s in samples]
    crowd = R.padded_crowd(
        len(samples),
        max([len(s.anchors) for s in samples], default=0),
        max([len(s.discs) for s in samples], default=0),
        max([len(s.walls) for s in samples], default=0),
        max([len(w) for w in wdiscs], default=0),
        scenario.track_x,
        scenario.track_y,
    )
    for e, (s, wd) in enumerate(zip(samples, wdiscs, strict=True)):
        crowd.counts[e] = (len(s.anchors), len(s.discs), len(s.walls), len(wd))
        crowd.anchors[e, : len(s.anchors)] = s.anchors
        crowd.discs[e, : len(s.discs)] = s.discs
        crowd.disc_group[e, : len(s.discs)] = s.disc_group
        crowd.walls[e, : len(s.walls)] = s.walls
        crowd.wall_discs[e, : len(wd)] = wd
        crowd.agents[e, : len(s.agents)] = s.agents
        crowd.t0[e] = s.t0
    return crowd


def sample_each(cfg: Config, scenario: Scenario, streams: np.ndarray, seeds: np.ndarray) -> Chunk:
    """The chunk of the episodes whose PCG64 ``streams`` and kernel ``seeds`` are given,
    drawn episode by episode (``Scenario.sample``): the reference of
    ``Scenario.sample_many``."""
    rng = np.random.Generator(np.random.PCG64(0))  # put at each episode's stream in turn
    samples = []
    for words in streams:
        set_stream(rng, words)
        samples.append(scenario.sample(rng))
    poses = np.stack([s.pose for s in samples])
    redraws = np.array([s.redraws for s in samples], dtype=np.int64)
    return Chunk(seeds, poses, stack_samples(samples, cfg, scenario), redraws)


def sample_chunk(cfg: Config, scenario: Scenario, idx: np.ndarray) -> Chunk:
    """Seeds and padded kernel inputs of the episodes ``idx``: all at once where the
    scenario can draw them so (``Scenario.sample_many``), else episode by episode."""
    streams, seeds = episode_streams(cfg, idx)
    drawn = scenario.sample_many(streams, wall_disc_spacing(cfg.controller))
    if drawn is None:
        return sample_each(cfg, scenario, streams, seeds)
    return Chunk(seeds, *drawn)
