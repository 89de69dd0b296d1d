"""Many all-in-process mixed-fleet environments stepped in one vectorised call.

Every UAV moves by the ideal heading rule; UAVs K..M-1 carry the twin's noise (the first K
are noiseless, as physical ones would be). Env e with seed s gives exactly the numbers a
``MixedFleetEnv`` with ``reset(seed=s)`` gives for the same actions: both use the same
functions, and noise is a counter-based stream keyed by the seed.

An env that reaches the episode's last slot reports truncated and starts its next episode
at once (auto-reset), like ``reset()`` without a seed on the single env: same noise key,
next episode number. The observation returned for that step is the new episode's first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import motion, noise
from .scenario import Scenario
from .twin.rewards import slot_rewards

EPISODE_STRIDE = np.uint64(1 << 24)  # counters: episode * stride + slot, slot < 2^24


@dataclass
class BatchedStep:
    obs: np.ndarray
    reward: np.ndarray
    sum_rate: np.ndarray
    per_uav: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    final_obs: np.ndarray
    """Observation at the end of each env's slot, before any auto-reset."""


def observe(xy: np.ndarray, sc: Scenario) -> np.ndarray:
    """Normalised UAV positions in [0, 1], flattened to (..., 2M), float32."""
    size = np.array([sc.area.width_m, sc.area.height_m])
    return (xy / size).reshape(*xy.shape[:-2], xy.shape[-2] * xy.shape[-1]).astype(np.float32)


class BatchedMixedFleet:
    def __init__(self, sc: Scenario, n_envs: int, physical: int = 0, delta: float | None = None, noise_model: str | None = None) -> None:
        m = sc.uavs.count
        if not 0 <= physical <= m:
            raise ValueError(f"physical must be in [0, {m}], got {physical}")
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self.sc = sc
        self.n_envs = n_envs
        self.physical = physical
        self.delta = sc.twin.delta if delta is None else float(delta)
        if not self.delta >= 0:
            raise ValueError(f"delta is a variance: must be >= 0, got {delta}")
        self.noise_model = noise_model or sc.twin.noise_model
        self.virtual = np.arange(m) >= physical
        self.users = sc.user_xy()
        self.size = (sc.area.width_m, sc.area.height_m)
        self.hangar = np.asarray(sc.uavs.hangar_xy_m, dtype=float)
        self.xy = np.tile(self.hangar, (n_envs, m, 1))
        self.keys = np.zeros(n_envs, dtype=np.uint64)
        self.episode = np.zeros(n_envs, dtype=np.uint64)
        self.slot = np.zeros(n_envs, dtype=np.int64)

    def reset(self, seeds) -> np.ndarray:
        seeds = np.broadcast_to(np.asarray(seeds, dtype=np.int64), (self.n_envs,))
        self.keys = np.array([noise.stream_key(int(s)) for s in seeds], dtype=np.uint64)
        self.episode[:] = 0
        self._restart(np.ones(self.n_envs, dtype=bool))
        return observe(self.xy, self.sc)

    def _restart(self, which: np.ndarray) -> None:
        self.xy[which] = self.hangar
        self.slot[which] = 0

    def next_episode(self, which: np.ndarray) -> None:
        """Start the next episode of the same noise streams where ``which`` is set."""
        self.episode[which] += np.uint64(1)
        self._restart(which)

    def state(self) -> dict:
        return {"xy": self.xy.copy(), "keys": self.keys.copy(), "episode": self.episode.copy(), "slot": self.slot.copy()}

    def load_state(self, st: dict) -> None:
        self.xy, self.keys, self.episode, self.slot = (np.array(st[k]) for k in ("xy", "keys", "episode", "slot"))

    def step(self, actions, physical=None) -> BatchedStep:
        """``physical(current_xy, intended_xy) -> actual_xy`` replaces the first K UAVs'
        ideal moves with where the mirrored vehicles really went (the mixed-fleet env)."""
        heads = motion.decode(np.asarray(actions), self.sc.uavs.count)
        nxt = motion.move(self.xy, heads, self.sc.step_m, self.size)
        if physical is not None and self.physical:
            nxt[:, : self.physical] = physical(self.xy[:, : self.physical], nxt[:, : self.physical])
        self.xy = nxt
        counters = self.episode * EPISODE_STRIDE + self.slot.astype(np.uint64)
        r = slot_rewards(self.xy, self.users, self.sc, self.virtual, self.delta, self.noise_model, self.keys, counters)
        self.slot += 1
        truncated = self.slot >= self.sc.episode.slots
        final_obs = observe(self.xy, self.sc)
        obs = final_obs
        if truncated.any():
            self.next_episode(truncated)
            obs = observe(self.xy, self.sc)
        return BatchedStep(obs, r.train, r.sum_rate, r.per_uav, np.zeros(self.n_envs, dtype=bool), truncated, final_obs)
