"""The learning curve in one basis: the greedy policy's R in the physical space, sampled at
a fixed period of transitions.

Every UAV is real and noiseless there: the true world where the scenario has one (its
physical UAVs report rates), else the scenario's own model, which is then the truth. This
is the curve every figure draws. The training return (physical UAVs in the truth, virtual
ones in the twin's model, with its noise) is another basis, kept under its own names in
episodes.csv (``train_return``, ``train_basis_return``) and never on this curve's axis.
"""

from __future__ import annotations

import time

import numpy as np

from mavtwin.agent.qnet import QNet
from mavtwin.agent.rollout import rollout
from mavtwin.envs.physical_space import PhysicalSpace


class PhysicalCurve:
    """``due(steps)`` after each batched step; ``record(qnet, steps)`` then flies the greedy
    policy over ``episodes`` fixed episodes, batched, and keeps {"step", "physical_R"}
    (per-slot sum rate)."""

    def __init__(self, space: PhysicalSpace, every: int, episodes: int, points: list[dict] | None = None) -> None:
        self.sc, self.every = space.sc, every
        self.env = space.worlds(episodes)
        self.seeds = np.arange(episodes)
        self.points: list[dict] = list(points or [])
        self.t0 = time.perf_counter()
        self.seconds = 0.0
        """Spent measuring, this session."""

    def due(self, steps: int) -> bool:
        if not self.every:
            return False
        last = self.points[-1]["step"] if self.points else -1
        return last < 0 or steps // self.every > last // self.every

    def record(self, qnet: QNet, steps: int) -> dict:
        t = time.perf_counter()
        r = rollout(qnet, self.env, self.seeds).physical / self.sc.episode.slots
        self.seconds += time.perf_counter() - t
        self.points.append({"step": steps, "physical_R": r})
        return self.points[-1]

    @property
    def last(self) -> float | None:
        return self.points[-1]["physical_R"] if self.points else None
