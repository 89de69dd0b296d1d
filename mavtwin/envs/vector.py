"""``gymnasium.make_vec("mavtwin/MixedFleet-v0", num_envs=N)``: N worlds stepped in one call.

A ``gymnasium.vector.VectorEnv`` over the trainer's own batched worlds (``MixedWorlds``), so
a vector-env learner (CleanRL, skrl, TorchRL, Tianshou, or any loop of its own) gets the
trainer's speed instead of a ``SyncVectorEnv`` of N single envs.

- **Spaces**: the single env's, batched: ``MultiDiscrete([4^M] * N)`` for joint actions
  (``MultiDiscrete`` of shape (N, M) for ``actions="headings"``), observations
  ``Box(0, 1, (N, 2M), float32)``.
- **Autoreset**: ``AutoresetMode.SAME_STEP``. A world that reaches the episode's last slot
  starts its next episode in the same step: the step returns the new episode's first
  observation, and the finished episode's last one in ``info["final_obs"]`` (an object
  array, None for worlds still running) with its info in ``info["final_info"]``, each with
  its ``_final_obs`` / ``_final_info`` mask, exactly as Gymnasium's ``SyncVectorEnv`` in
  that mode gives them. Chosen because it is what the batched core does (it has the final
  observation and the next one at once), and because a learner then never sees a step whose
  action is ignored, which NEXT_STEP mode would add once an episode.
- **Seeds**: ``reset(seed=s)`` keys world i's noise stream with ``s + i`` (a list gives one
  seed per world), as ``SyncVectorEnv`` seeds its envs, so world i gives exactly the
  transitions of a single env reset with ``seed=s + i``. ``reset()`` without a seed starts
  every world's next episode of the same streams.
- **Infos**: per world, the single env's keys (``sum_rate``, ``uav_rates``, ``slot``,
  ``physical``, ``traffic_bytes``, ``energy_j``, and ``credit`` with ``credit="marginal"``),
  batched with their ``_key`` masks. ``traffic_bytes`` and ``energy_j`` are each MAVLink
  world's own vehicles' (0 for in-process worlds).
- **Physical UAVs**: as in the trainer, the first W worlds' K physical UAVs are MAVLink
  vehicles (``vehicles`` W*K URLs world-major, or ``launch=True`` with ``mavlink_worlds=W``)
  and the other worlds move theirs in-process by the ideal rule; ``backend="ideal"`` puts
  every world in-process. After every episode end the MAVLink vehicles are flown back to
  the hangar before the step returns. A lost vehicle truncates every world with
  ``info["lost"]``; then ``reset()``.
- **Credit**: a world has one reward, the twin's sum rate. Where the scenario's twin
  calibrates on reported rates, the N worlds share one twin model (the trainer's), refitted
  from all of them at each episode end: after the first episode their rewards are no longer
  those of N independent single envs, each of which calibrates alone.

Bad input (a wrong action shape, a non-integer or out-of-range action) raises ``ValueError``
naming the expected shape, before any world moves.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from mavtwin.envs.fleet_options import action_mode, make_worlds, scenario_of, start_episodes
from mavtwin.errors import ConfigError
from mavtwin.link.session import LinkError
from mavtwin.model import motion
from mavtwin.model.scenario import Scenario


class MixedFleetVectorEnv(gym.vector.VectorEnv):
    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, scenario: str | Scenario = "paper", physical: int = 0, delta: float | None = None,
                 noise_model: str | None = None, credit: str = "shared", vehicles: list[str] | None = None, clock: str | None = None,
                 launch: bool = False, physical_space: bool = False, backend: str = "mavlink", mavlink_worlds: int | None = None,
                 log_dir: str | None = None, signing_key_file: str | None = None, actions: str | None = None,
                 render_mode: str | None = None, max_episode_steps: int | None = None) -> None:
        self.sc = scenario_of(scenario)
        m = self.sc.uavs.count
        if max_episode_steps is not None and max_episode_steps != self.sc.episode.slots:
            raise ConfigError(f"max_episode_steps: an episode is the scenario's {self.sc.episode.slots} slots, got {max_episode_steps}")
        self.actions = action_mode(actions, m)
        self.worlds = make_worlds(self.sc, num_envs, physical=physical, delta=delta, noise_model=noise_model, credit=credit,
                                  vehicles=vehicles, clock=clock, launch=launch, physical_space=physical_space, backend=backend,
                                  mavlink_worlds=mavlink_worlds, log_dir=log_dir, signing_key_file=signing_key_file)
        self.num_envs, self.physical, self.credit, self.delta = num_envs, self.worlds.physical, credit, self.worlds.delta
        self.single_action_space = (gym.spaces.Discrete(motion.HEADINGS**m) if self.actions == "joint"
                                    else gym.spaces.MultiDiscrete([motion.HEADINGS] * m))
        self.single_observation_space = gym.spaces.Box(0.0, 1.0, (2 * m,), np.float32)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.render_mode = render_mode
        self._seeded = False
        self._restarted = False
        self._lost: str | None = None

    @property
    def fleet(self):
        """The physical UAVs of the MAVLink worlds (None where every world is in-process)."""
        return self.worlds.uavs

    # -- Gymnasium's vector API ------------------------------------------------------------------
    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if options and "reset_mask" in options:
            raise ConfigError("options['reset_mask']: this env's worlds always end their episodes together (fixed length, "
                              "never terminated), so it resets all of them; call reset() without a mask")
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        seeds = self._seeds(seed)
        self._seeded |= seeds is not None
        self._lost = start_episodes(self.worlds, seeds, self._restarted)
        self._restarted = False
        return self.worlds.observe(), self._infos(None, np.zeros(self.num_envs, dtype=bool))

    def _seeds(self, seed) -> np.ndarray | None:
        """Each world's seed, or None to go on with the streams it has."""
        n = self.num_envs
        if seed is None or (isinstance(seed, (list, tuple)) and all(s is None for s in seed) and len(seed) == n):
            return None if self._seeded else self.np_random.integers(0, 2**62, n)
        if isinstance(seed, (int, np.integer)):
            return int(seed) + np.arange(n)
        seeds = list(seed)
        if len(seeds) != n or not all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) for s in seeds):
            raise ConfigError(f"seed must be an int (world i gets seed + i), or a list of num_envs={n} ints, got {seed!r}")
        return np.array(seeds, dtype=np.int64)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        headings = self._headings(actions)
        if self._lost is not None:
            raise RuntimeError(f"the episode ended with a lost vehicle ({self._lost}); call reset()")
        n = self.num_envs
        try:
            out = self.worlds.step(headings)
        except LinkError as exc:  # nothing moved: every world ends its episode here
            self._lost = str(exc)
            obs, done = self.worlds.observe(), np.ones(n, dtype=bool)
            infos = self._finals(obs, done, None, {"lost": self._lost})
            return obs, np.zeros(n), np.zeros(n, dtype=bool), done, {**infos, **self._infos(None, done)}
        done = out.truncated
        infos: dict[str, Any] = {}
        self._restarted = bool(done.any())  # the core auto-resets; reset() must not do it twice
        if done.any():
            infos = self._finals(out.final_obs, done, out, self.worlds.episode_end())
            try:
                self.worlds.home()  # the worlds auto-reset: fly the vehicles back to the hangar
            except LinkError as exc:
                self._lost = str(exc)
        infos.update(self._infos(out, done))
        return out.obs, np.asarray(out.reward, dtype=np.float64), np.zeros(n, dtype=bool), done.copy(), infos

    def _headings(self, actions) -> np.ndarray:
        """Actions -> headings (N, M), or ValueError naming the expected shape."""
        n, m = self.num_envs, self.sc.uavs.count
        a = np.asarray(actions)
        if self.actions == "joint":
            want, top = (n,), motion.HEADINGS**m
            what = f"one joint action per world: integers in [0, {top}), shape ({n},)"
        else:
            want, top = (n, m), motion.HEADINGS
            what = f"one heading per UAV and world: integers in 0..3, shape ({n}, {m})"
        if a.shape != want or not np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_ or (a.size and (a.min() < 0 or a.max() >= top)):
            got = f"shape {a.shape}, dtype {a.dtype}" + (f", range [{a.min()}, {a.max()}]" if a.size and np.issubdtype(a.dtype, np.number) else "")
            raise ConfigError(f"actions must be {what}; got {got}")
        return motion.decode(a, m) if self.actions == "joint" else a.astype(np.int64)

    # -- infos, as SyncVectorEnv builds them from the single env's ---------------------------------
    def _infos(self, out, done: np.ndarray) -> dict[str, Any]:
        """This step's info per world, batched; a world that just restarted has its new
        episode's (as the single env's reset gives it)."""
        n, m = self.num_envs, self.sc.uavs.count
        traffic, energy = self.worlds.totals_by_world()
        if out is None:
            sum_rate, rates, credit = np.full(n, np.nan), np.zeros((n, m)), np.zeros((n, m))
        else:
            sum_rate = np.where(done, np.nan, out.sum_rate)
            rates = np.where(done[:, None], 0.0, out.per_uav)
            credit = np.where(done[:, None], 0.0, out.marginal) if out.marginal is not None else None
        info = {"sum_rate": sum_rate, "uav_rates": rates, "slot": self.worlds.core.slot.astype(np.int64),
                "physical": np.full(n, self.physical, dtype=np.int64), "traffic_bytes": traffic, "energy_j": energy}
        if self.credit == "marginal":
            info["credit"] = credit
        if self._lost is not None:
            info["lost"] = np.full(n, self._lost, dtype=object)
        out_info: dict[str, Any] = {}
        for key, value in info.items():
            out_info[key], out_info[f"_{key}"] = value, np.ones(n, dtype=bool)
        return out_info

    def _finals(self, final_obs: np.ndarray, done: np.ndarray, out, extra: dict) -> dict[str, Any]:
        """``final_obs`` and ``final_info`` for the worlds that ended (once an episode: built
        with Gymnasium's own batching, so they are what SyncVectorEnv gives)."""
        traffic, energy = self.worlds.totals_by_world()
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(done):
            one: dict[str, Any] = {
                "sum_rate": float(out.sum_rate[i]) if out is not None else float("nan"),
                "uav_rates": out.per_uav[i].copy() if out is not None else np.zeros(self.sc.uavs.count),
                "slot": self.sc.episode.slots if out is not None else int(self.worlds.core.slot[i]),
                "physical": self.physical, "traffic_bytes": int(traffic[i]), "energy_j": float(energy[i])}
            if self.credit == "marginal":
                one["credit"] = out.marginal[i].copy() if out is not None else np.zeros(self.sc.uavs.count)
            one.update(extra)
            infos = self._add_info(infos, {"final_obs": final_obs[i].copy(), "final_info": one}, int(i))
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        self.worlds.close()
