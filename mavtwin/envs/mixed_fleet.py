"""``mavtwin/MixedFleet-v0``: a Gymnasium env over a mixed fleet of physical and virtual UAVs.

**Action space**: ``Discrete(4^M)`` (``actions="joint"``, the default up to M = 8). UAV j
takes heading ``(a // 4^j) % 4``, where 0 is north, 1 east, 2 south and 3 west. It moves
``v * tau`` that way, clipped to the area. ``actions="headings"`` (the default past M = 8,
where 4^M stops being a usable output layer) is ``MultiDiscrete([4] * M)``: one heading per
UAV, the trainer's own form.

**Observation space**: ``Box(0, 1, (2M,), float32)``, the UAV positions (x east, y north)
divided by the area's size.

**Reward**: the twin's sum rate for the slot, in bit/s/Hz. It carries the twin's noise where
UAVs are virtual. The noiseless (physical-space) value is in ``info["sum_rate"]``.

**Credit**: ``credit="marginal"`` (per-pair noise only) adds ``info["credit"]``, each UAV's
marginal gain (the twin's sum rate less what it would be without that UAV), the
per-UAV reward the trainer's marginal credit learns from. The reward stays the sum: a
single-agent env has one reward (the PettingZoo env gives each UAV its own).

**Episode end**:
- ``truncated`` at ``episode.slots`` slots (a time limit);
- ``truncated`` with ``info["lost"]`` when a physical vehicle is lost: silent for 3
  heartbeat periods, or no telemetry for its slot;
- never ``terminated``: no state of this task is terminal.

**Physical UAVs**: UAVs 0..K-1 are MAVLink vehicles. Give ``vehicles`` (K URLs) and, for a
``sim_vehicles --lockstep`` fleet, ``clock`` (its URL); or ``launch=True`` to start a
lockstep fleet of K vehicles. Each slot such a UAV gets the velocity set-point that would
carry it to its ideal next position. Its position for the reward is whatever telemetry then
says. The physical-space evaluation mode (``physical_space=True``) makes all M UAVs MAVLink
vehicles with no noise. ``backend="ideal"`` instead moves the physical UAVs in-process by
the ideal rule, noiselessly, with no MAVLink. Where the scenario's ``twin.physical_rates``
is "reported", a physical UAV's rates are the ones it measured of the true world and
reported over MAVLink (on the ideal backend: that world's rates, computed in-process), and
at an episode's end ``info`` carries the twin's error over it (``twin_residual_var``, in
delta's units) and the channel its model refitted to. ``log_dir`` records each vehicle link, both
ways, as ``log_dir/vehicle-NN.tlog``. ``signing_key_file`` signs the link with MAVLink 2
signing (and a launched fleet with it).

**Reset**: every UAV starts at the hangar; physical ones are flown back to it. ``seed``
keys the twin's noise stream. ``reset()`` without a seed starts the next episode of the
same stream, which is how ``BatchedMixedFleet`` auto-resets, so both give identical numbers.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from mavtwin.envs.episode import OneWorld
from mavtwin.envs.fleet_options import action_mode, scenario_of
from mavtwin.errors import ConfigError
from mavtwin.model import motion
from mavtwin.model.scenario import Scenario
from mavtwin.twin.physical import PhysicalUAVs


class MixedFleetEnv(gym.Env[np.ndarray, np.int64]):
    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str | Scenario = "paper",
        physical: int = 0,
        delta: float | None = None,
        noise_model: str | None = None,
        vehicles: list[str] | None = None,
        clock: str | None = None,
        launch: bool = False,
        physical_space: bool = False,
        backend: str = "mavlink",
        log_dir: str | None = None,
        signing_key_file: str | None = None,
        actions: str | None = None,
        credit: str = "shared",
        render_mode: str | None = None,
    ) -> None:
        self.sc = scenario_of(scenario)
        mm = self.sc.uavs.count
        self.actions = action_mode(actions, mm)
        self.episode = OneWorld(self.sc, physical=physical, delta=delta, noise_model=noise_model, credit=credit,
                                vehicles=vehicles, clock=clock, launch=launch, physical_space=physical_space, backend=backend,
                                log_dir=log_dir, signing_key_file=signing_key_file)
        self.worlds = self.episode.worlds
        self.physical = self.worlds.physical
        self.physical_space = physical_space
        self.credit = credit
        self.delta = self.worlds.delta
        self.action_space = gym.spaces.Discrete(motion.HEADINGS**mm) if self.actions == "joint" else gym.spaces.MultiDiscrete([motion.HEADINGS] * mm)
        self.observation_space = gym.spaces.Box(0.0, 1.0, (2 * mm,), np.float32)
        self.render_mode = render_mode

    @property
    def fleet(self) -> PhysicalUAVs | None:
        """The physical UAVs (None on the ideal backend or with K = 0)."""
        return self.worlds.uavs

    def _headings(self, action) -> np.ndarray:
        if self.actions == "joint":
            if not (isinstance(action, (int, np.integer)) and 0 <= action < self.action_space.n) and not self.action_space.contains(action):
                raise ConfigError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
            return motion.decode(np.array([action]), self.sc.uavs.count)
        a = np.asarray(action)
        if a.shape != (self.sc.uavs.count,) or not np.issubdtype(a.dtype, np.integer) or not self.action_space.contains(a.astype(np.int64)):
            raise ConfigError(f"action must be {self.sc.uavs.count} headings in 0..3, got {action!r}")
        return a.astype(np.int64)[None]

    # -- Gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.episode.reset(seed, self.np_random)
        return self.episode.observe(), self._info(None)

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        slot = self.episode.step(self._headings(action))
        out = slot.out
        if out is None:  # a lost vehicle: nothing moved, the episode ends here
            return self.episode.observe(), 0.0, False, True, self._info(None)
        return out.final_obs[0], float(out.reward[0]), False, slot.truncated, {**self._info(out), **slot.episode_end}

    def _info(self, out) -> dict[str, Any]:
        traffic, energy = self.worlds.totals()
        info: dict[str, Any] = {
            "sum_rate": float(out.sum_rate[0]) if out is not None else float("nan"),
            "uav_rates": out.per_uav[0].copy() if out is not None else np.zeros(self.sc.uavs.count),
            "slot": self.episode.slot_index(out),
            "physical": self.physical,
            "traffic_bytes": traffic,
            "energy_j": energy,
        }
        if self.credit == "marginal":
            info["credit"] = out.marginal[0].copy() if out is not None else np.zeros(self.sc.uavs.count)
        if self.episode.lost is not None:
            info["lost"] = self.episode.lost
        return info

    def traffic(self) -> list[dict]:
        """Per physical vehicle: bytes and messages each way, by type, and sequence-gap loss."""
        return self.fleet.traffic() if self.fleet else []

    def close(self) -> None:
        self.episode.close()
