"""Many mixed-fleet worlds stepped in one vectorised call: the pure core of every env here.

A slot has two phases, and the core makes no call out between them:
1. ``intend(headings)``: where the ideal heading rule takes every UAV, (E, M, 2);
2. ``commit(xy)``: the positions the UAVs really reached (the intended ones, or the
   mirrored positions of MAVLink vehicles for the physical UAVs), and the slot's rewards.
``step(headings)`` is both at once, for all-in-process worlds. UAVs K..M-1 are virtual: the
twin's model, with its noise. The first K are physical and noiseless: under the paper's
assumption (``twin.physical_rates = "model"``) their rates are the model's at their
positions; where they report (``"reported"``), the rates they measured of the true world
(MAVLink vehicles' reports, or for in-process worlds that world computed here), unless
the core is the twin's own view (``model_only``: snapshot selection), where they are the
twin's model's too. Env e with seed s gives exactly the numbers a
``MixedFleetEnv`` with ``reset(seed=s)`` gives for the same actions: both use the same
functions, and noise is a counter-based stream keyed by the seed.

An env that reaches the episode's last slot reports truncated and starts its next episode
at once (auto-reset), like ``reset()`` without a seed on the single env: same noise key,
next episode number. The observation returned for that step is the new episode's first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.model import mobility, motion, noise, objectives
from mavtwin.model.calibration import TwinChannel
from mavtwin.model.plane import observe
from mavtwin.model.rewards import SlotRewards, measured_rewards, slot_rewards
from mavtwin.model.scenario import Scenario
from mavtwin.oracle.truth import truth_of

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
    marginal: np.ndarray | None = None
    """(E, M) each UAV's marginal gain in the twin's view, where the core was asked for it."""
    objective: np.ndarray | None = None
    """(E,) the slot's increment of the scenario's objective, noiseless (the physical space's
    reward): ``sum_rate`` itself under the paper's reward."""

    def __post_init__(self) -> None:
        if self.objective is None:
            self.objective = self.sum_rate


class BatchedMixedFleet:
    def __init__(self, sc: Scenario, n_envs: int, physical: int = 0, delta: float | None = None, noise_model: str | None = None,
                 marginal: bool = False, model_only: bool = False, first_episode: int = 0) -> None:
        m = sc.uavs.count
        if not 0 <= physical <= m:
            raise ConfigError(f"physical must be in [0, {m}], got {physical}")
        if n_envs < 1:
            raise ConfigError(f"n_envs must be >= 1, got {n_envs}")
        self.sc = sc
        self.n_envs = n_envs
        self.physical = physical
        self.delta = sc.twin.delta if delta is None else float(delta)
        if not self.delta >= 0:
            raise ConfigError(f"delta is a variance: must be >= 0, got {delta}")
        self.noise_model = noise_model or sc.twin.noise_model
        if marginal and not sc.plain_reward:
            raise ConfigError(f"marginal credit splits the unweighted sum rate; reward.objective is {sc.reward.objective!r}"
                              + (" with user weights" if sc.users_w else ""))
        if sc.moving and sc.mobility.known == "episode-start" and self.noise_model != "per_pair":
            raise ConfigError("users known only from the episode's start need noise_model 'per_pair' (each user rated from each UAV)")
        if not sc.plain_reward and self.noise_model != "per_pair":
            raise ConfigError("a weighted or fair objective needs noise_model 'per_pair' (each user's rate in the twin's view)")
        if marginal and self.noise_model != "per_pair":
            raise ConfigError(f"marginal gains need noise_model 'per_pair' (the {self.noise_model!r} model's noise is on the sum alone)")
        self.marginal = marginal
        self.reported = sc.twin.physical_rates == "reported"
        self.model_only = model_only
        """The twin's own view: physical UAVs' rates from its (calibrated) model, never the truth."""
        self.model = TwinChannel(sc.channel)
        """The twin's rate model for its virtual UAVs (calibration replaces its channel and map)."""
        self.measured: tuple[np.ndarray, np.ndarray] | None = None
        """The last slot's physical UAV positions (E, K, 2) and their measured rates (E, K, N)."""
        self.virtual = np.arange(m) >= physical
        self.users = sc.user_xy()
        self.size = sc.size_m
        self.hangar = sc.hangar
        self.xy = sc.hangar_tiles(n_envs)
        self.keys = np.zeros(n_envs, dtype=np.uint64)
        self.episode = np.zeros(n_envs, dtype=np.uint64)
        self.slot = np.zeros(n_envs, dtype=np.int64)
        self.first_episode = np.uint64(first_episode)
        """The episode number a reset starts from: moving users walk each episode's own paths,
        and the physical space judges on ``mobility.JUDGED_EPISODE``, which no training reaches."""
        self.weights = sc.user_weights()
        self.cum = np.zeros((2, n_envs, len(self.users)))
        """Each user's rate summed over the episode so far, in the twin's view and noiseless
        (the fair objectives' state; unused under the paper's reward)."""
        self._intended: np.ndarray | None = None

    def set_physical(self, k: int) -> None:
        """From the next slot on, K = ``k`` physical UAVs (0..k-1); the rest are virtual, on the
        twin's model as calibrated so far (a K schedule's step)."""
        if not 0 <= k <= self.sc.uavs.count:
            raise ConfigError(f"physical must be in [0, {self.sc.uavs.count}], got {k}")
        self.physical = k
        self.virtual = np.arange(self.sc.uavs.count) >= k

    def reset(self, seeds) -> np.ndarray:
        seeds = np.broadcast_to(np.asarray(seeds, dtype=np.int64), (self.n_envs,))
        self.keys = np.array([noise.stream_key(int(s)) for s in seeds], dtype=np.uint64)
        self.episode[:] = self.first_episode
        self._restart(np.ones(self.n_envs, dtype=bool))
        return observe(self.xy, self.sc)

    def _restart(self, which: np.ndarray) -> None:
        self.xy[which] = self.hangar
        self.slot[which] = 0
        self.cum[:, which] = 0.0

    def next_episode(self, which: np.ndarray) -> None:
        """Start the next episode of the same noise streams where ``which`` is set."""
        self.episode[which] += np.uint64(1)
        self._restart(which)

    def state(self) -> dict:
        return {"xy": self.xy.copy(), "keys": self.keys.copy(), "episode": self.episode.copy(), "slot": self.slot.copy(),
                "cum": self.cum.copy()}

    def load_state(self, st: dict) -> None:
        self.xy, self.keys, self.episode, self.slot = (np.array(st[k]) for k in ("xy", "keys", "episode", "slot"))
        self.cum = np.array(st["cum"]) if "cum" in st else np.zeros((2, self.n_envs, len(self.users)))  # (older checkpoints: the sum)

    def intend(self, headings) -> np.ndarray:
        """Phase 1: headings (E, M) -> where the ideal rule takes each UAV, (E, M, 2)."""
        h = np.asarray(headings)
        if h.shape != self.xy.shape[:2]:
            raise ValueError(f"headings must have shape (n_envs, M) = {self.xy.shape[:2]}, got {h.shape}")
        self._intended = motion.move(self.xy, h, self.sc.step_m, self.size)
        return self._intended

    def commit(self, xy: np.ndarray | None = None, measured: np.ndarray | None = None) -> BatchedStep:
        """Phase 2: the UAVs are at ``xy`` (default: where ``intend`` said); rewards, slot end.
        ``measured`` (W, K, N): the first W worlds' physical UAVs' reported rates (NaN where a
        vehicle has reported none yet: the twin's model stands in); the other worlds' physical
        UAVs measure the true world in-process."""
        if self._intended is None:
            raise RuntimeError("commit() needs intend() first")
        self.xy = self._intended if xy is None else np.asarray(xy, dtype=float)
        self._intended = None
        counters = self.episode * EPISODE_STRIDE + self.slot.astype(np.uint64)
        if self.reported:
            phys = self._physical_rates(measured)
            r = measured_rewards(self.xy, self.users, self.sc.uavs.height_m, self.model, phys, self.delta, self.noise_model,
                                 self.keys, counters, self.marginal)
        elif self.sc.moving:
            r = self._moving_rewards(counters)
        else:
            r = slot_rewards(self.xy, self.users, self.sc, self.virtual, self.delta, self.noise_model, self.keys, counters, self.marginal)
        reward, objective = self._objective(r)
        self.slot += 1
        truncated = self.slot >= self.sc.episode.slots
        final_obs = observe(self.xy, self.sc)
        obs = final_obs
        if truncated.any():
            self.next_episode(truncated)
            obs = observe(self.xy, self.sc)
        return BatchedStep(obs, reward, r.sum_rate, r.per_uav, np.zeros(self.n_envs, dtype=bool), truncated, final_obs, r.marginal,
                           objective)

    def _moving_rewards(self, counters: np.ndarray) -> SlotRewards:
        """The slot's rewards with the users where they are at its end (``mobility``): one call
        per (episode, slot) among the envs, which in training all share."""
        sc, known = self.sc, self.sc.mobility.known
        at = np.stack([self.episode.astype(np.int64), self.slot], axis=1)
        groups = [np.flatnonzero((at == key).all(1)) for key in np.unique(at, axis=0)]
        parts = []
        for idx in groups:
            ep, sl = (int(v) for v in at[idx[0]])
            believed = mobility.users_at(sc, ep, 0) if known == "episode-start" else None
            parts.append(slot_rewards(self.xy[idx], mobility.users_at(sc, ep, sl + 1), sc, self.virtual, self.delta, self.noise_model,
                                      self.keys[idx], counters[idx], self.marginal, model_users=believed))
        return parts[0] if len(parts) == 1 else _gather(parts, groups, self.n_envs)

    def _objective(self, r) -> tuple[np.ndarray, np.ndarray]:
        """(the twin's reward, the noiseless objective) of this slot: the sums themselves under
        the paper's reward, else the scenario's objective's increments (``objectives``)."""
        if self.sc.plain_reward:
            return r.train, r.sum_rate
        rw, t = self.sc.reward, self.sc.episode.slots
        train, self.cum[0] = objectives.increment(rw.objective, r.train_users, self.cum[0], self.weights, t, rw.rate_floor)
        phys, self.cum[1] = objectives.increment(rw.objective, r.served, self.cum[1], self.weights, t, rw.rate_floor)
        return train, phys

    def _physical_rates(self, measured: np.ndarray | None) -> np.ndarray:
        """(E, K, N): reported for the first W worlds, the truth's for the rest."""
        k = self.physical
        if self.model_only:
            phys = self.model.rates_by_uav(self.xy[:, :k], self.users, self.sc.uavs.height_m)
            self.measured = (self.xy[:, :k].copy(), phys)
            return phys
        phys = np.empty((self.n_envs, k, len(self.users)))
        w = 0 if measured is None else len(measured)
        if k and w < self.n_envs:  # loaded here, not before: a MAVLink-only run never loads the truth
            phys[w:] = truth_of(self.sc).rates_by_uav(self.xy[w:, :k])
            every = self.sc.twin.report_every
            if every > 1:  # the in-process UAVs report as the MAVLink ones do: on every every-th slot of the episode
                phys[w:][(self.slot[w:] + 1) % every != 0] = np.nan
        if w:
            phys[:w] = measured
        gap = np.isnan(phys).any(-1)  # (E, K): no report for this slot (none yet, or between reports)
        if gap.any():  # calibration sees what was measured (NaN where nothing was), the rewards the model there
            self.measured = (self.xy[:, :k].copy(), phys.copy())
            model = self.model.rates_by_uav(self.xy[:, :k], self.users, self.sc.uavs.height_m)
            return np.where(gap[..., None], model, phys)
        self.measured = (self.xy[:, :k].copy(), phys)  # a copy: an auto-reset moves self.xy back to the hangar
        return phys

    def step(self, headings) -> BatchedStep:
        """One slot of all-in-process worlds: intend, then commit where intended."""
        self.intend(headings)
        return self.commit()


def _gather(parts: list[SlotRewards], groups: list[np.ndarray], n: int) -> SlotRewards:
    """One ``SlotRewards`` over every env from the parts computed for each group of them."""
    out = {}
    for name in SlotRewards.__dataclass_fields__:
        if getattr(parts[0], name) is None:
            out[name] = None
            continue
        first = getattr(parts[0], name)
        arr = np.empty((n, *first.shape[1:]), dtype=first.dtype)
        for part, idx in zip(parts, groups):
            arr[idx] = getattr(part, name)
        out[name] = arr
    return SlotRewards(**out)
