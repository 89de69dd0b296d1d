"""One world's episode, for every single-world env: the Gymnasium env (``mixed_fleet.py``)
and the PettingZoo env (``parallel.py``) are thin adapters over it, so the seed rule, the
lost vehicle, the auto-reset and the episode end's merge are written once.

- ``reset(seed, rng)``: a given seed restarts the world's noise stream; the first reset
  without one draws a seed from ``rng``; later ones go on to the stream's next episode
  (unless the core already moved on at the time limit). Then the MAVLink vehicles fly home.
- ``step(headings)``: one slot. A lost vehicle (``LinkError``) truncates the episode with
  nothing moved, and every later step raises until ``reset()``. At the time limit the core
  auto-resets, and the slot carries the twin's error over the episode and its refit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mavtwin.envs.batched import BatchedStep
from mavtwin.envs.fleet_options import make_worlds, start_episodes, world_seed
from mavtwin.link.session import LinkError
from mavtwin.model.scenario import Scenario


@dataclass
class Slot:
    out: BatchedStep | None
    """The slot as the core gave it; None where a vehicle was lost (nothing moved)."""
    truncated: bool
    episode_end: dict = field(default_factory=dict)
    """At the episode's end, where physical UAVs report rates: the twin's error and refit."""


class OneWorld:
    def __init__(self, sc: Scenario, **fleet) -> None:
        """``fleet``: ``make_worlds``' keywords (physical, delta, vehicles, backend, ...)."""
        self.sc = sc
        self.worlds = make_worlds(sc, 1, mavlink_worlds=1 if fleet.get("vehicles") is not None else None, **fleet)
        self.lost: str | None = None
        """The lost vehicle's message, until the next reset."""
        self._seed: int | None = None
        self._restarted = False

    def reset(self, seed: int | None, rng: np.random.Generator) -> None:
        self._seed, seeds = world_seed(seed, self._seed, rng)
        self.lost = start_episodes(self.worlds, seeds, self._restarted)
        self._restarted = False

    def step(self, headings: np.ndarray) -> Slot:
        if self.lost is not None:
            raise RuntimeError(f"the episode ended with a lost vehicle ({self.lost}); call reset()")
        try:
            out = self.worlds.step(headings)
        except LinkError as exc:  # a lost vehicle, or a lockstep clock that stopped answering
            self.lost = str(exc)
            return Slot(None, True)
        truncated = bool(out.truncated[0])
        self._restarted = truncated  # the core auto-resets; reset() must not do it twice
        return Slot(out, truncated, self.worlds.episode_end() if truncated else {})

    def slot_index(self, out: BatchedStep | None) -> int:
        """The slot the world is at: the episode's length right after its last slot."""
        return self.sc.episode.slots if out is not None and out.truncated[0] else int(self.worlds.core.slot[0])

    def observe(self) -> np.ndarray:
        return self.worlds.observe()[0]

    def close(self) -> None:
        self.worlds.close()
