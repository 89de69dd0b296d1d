"""A training run's random streams, all from its one seed: ``np.random.SeedSequence(seed)``
spawns one child per stream, so no two streams overlap, and a seed names the whole run.

The streams, in spawn order (the order is the contract: a new stream goes at the end, so
that the old ones keep their numbers):

- ``network``: torch's seed for the Q-network's initialisation;
- ``replay``: the torch generator that draws the replay's minibatches;
- ``exploration``: the numpy generator of ε-greedy and guided exploration;
- ``worlds``: the training worlds' first episode seeds (their noise streams; every later
  episode follows from its world's seed);
- ``selection``: the episodes that the snapshot selector scores in the twin.

The judge's episodes are not a run's: the physical-space score and learning curve fly the
fixed episodes 0 … E−1 for every run, so that every configuration and seed is judged on the
same ones. Episode seeds drawn here are 63-bit, so they never meet those.

Under one seed every configuration (K, δ, noise model) draws the same numbers: that is what
makes a reproduce's differences paired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SEED_STREAM = "seedsequence-1"
"""Which rule made a run's random numbers from its seed (kept in each sweep run's record);
a kept run made by another rule (the arithmetic ``seed * 100003 + i`` of before) is trained
again rather than paired with these."""
_STREAMS = ("network", "replay", "exploration", "worlds", "selection")


@dataclass(frozen=True)
class RunSeeds:
    network: int
    replay: int
    exploration: np.random.SeedSequence
    worlds: np.ndarray
    """(n_envs,) int64 episode seeds, distinct."""
    selection: np.ndarray
    """(select_episodes,) int64 episode seeds, distinct."""


def _episode_seeds(ss: np.random.SeedSequence, n: int) -> np.ndarray:
    seeds = (ss.generate_state(n, dtype=np.uint64) >> np.uint64(1)).astype(np.int64)  # 63 bits: an int64, never 0 … E−1 in practice
    if len(np.unique(seeds)) != n:  # 2^-63 per pair; said rather than assumed
        raise RuntimeError(f"SeedSequence gave a repeated episode seed among {n}")
    return seeds


def run_seeds(seed: int, n_envs: int = 1, select_episodes: int = 1) -> RunSeeds:
    """Every stream of the run with this ``seed`` (``n_envs`` training worlds,
    ``select_episodes`` selection episodes)."""
    kids = dict(zip(_STREAMS, np.random.SeedSequence(seed).spawn(len(_STREAMS))))
    return RunSeeds(network=int(kids["network"].generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)),
                    replay=int(kids["replay"].generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)),
                    exploration=kids["exploration"], worlds=_episode_seeds(kids["worlds"], n_envs),
                    selection=_episode_seeds(kids["selection"], select_episodes))
