"""Snapshot selection: every ``select_every`` transitions the greedy policy flies episodes in
the twin's own model (the training K, delta and noise, the channel as calibrated so far; the
physical UAVs' rates from that model too, never the truth), and the best snapshot is the one
kept. So selection flies nothing and costs nothing to price: the twin scores what it can
compute. Where the model is the truth (no world), that is the same as flying them."""

from __future__ import annotations

import copy
import time

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.qnet import QNet
from mavtwin.agent.rollout import rollout
from mavtwin.agent.seeds import run_seeds


class SnapshotSelector:
    def __init__(self, cfg: DQNConfig, twin, steps: int, best: dict | None = None) -> None:
        """``twin``: the batched worlds it scores in, as the twin models them (``MixedWorlds.twin_view``)."""
        self.every = cfg.select_every
        self.twin = twin
        self.seeds = run_seeds(cfg.seed, select_episodes=cfg.select_episodes).selection
        self.next = (steps // self.every + 1) * self.every if self.every else None
        self.best = best
        """{"score", "step", "qnet"} of the best snapshot so far (checkpointed)."""
        self.scores: list[dict] = []
        """Every rollout of this session: {"step", "score", "clock"} (clock: time.perf_counter())."""

    def _score(self, qnet: QNet, steps: int) -> float:
        score = rollout(qnet, self.twin, self.seeds).train
        self.scores.append({"step": steps, "score": score, "clock": time.perf_counter()})
        return score

    def offer(self, qnet: QNet, steps: int) -> None:
        """At an episode end: score the current network if a selection is due."""
        if self.next is None or steps < self.next:
            return
        self.next += self.every
        score = self._score(qnet, steps)
        if self.best is None or score > self.best["score"]:
            self.best = {"score": score, "step": steps, "qnet": copy.deepcopy(qnet.state_dict())}

    def finish(self, qnet: QNet, steps: int) -> int:
        """Load the kept snapshot into ``qnet`` (the last one if it scores as well); its step."""
        if self.best is None:
            return steps
        last = self._score(qnet, steps)
        if last >= self.best["score"]:
            self.best = {"score": last, "step": steps, "qnet": copy.deepcopy(qnet.state_dict())}
        qnet.load_state_dict(self.best["qnet"])
        return self.best["step"]
