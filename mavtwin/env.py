"""``mavtwin/MixedFleet-v0``: a Gymnasium env over a mixed fleet of physical and virtual UAVs.

**Action space**: ``Discrete(4^M)``. UAV j takes heading ``(a // 4^j) % 4``, where 0 is north,
1 east, 2 south and 3 west. It moves ``v * tau`` that way, clipped to the area.

**Observation space**: ``Box(0, 1, (2M,), float32)``, the UAV positions (x east, y north)
divided by the area's size.

**Reward**: the twin's sum rate for the slot, in bit/s/Hz. It carries the twin's noise where
UAVs are virtual. The noiseless (physical-space) value is in ``info["sum_rate"]``.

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
the ideal rule, noiselessly: what ``BatchedMixedFleet`` does, and no MAVLink. ``log_dir``
records each vehicle link, both ways, as ``log_dir/vehicle-NN.tlog``. ``signing_key_file``
signs the link with MAVLink 2 signing (and a launched fleet with it).

**Reset**: every UAV starts at the hangar; physical ones are flown back to it. ``seed``
keys the twin's noise stream. ``reset()`` without a seed starts the next episode of the
same stream, which is how ``BatchedMixedFleet`` auto-resets, so both give identical numbers.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .batched_env import BatchedMixedFleet, observe
from .link.session import LinkError
from .scenario import Scenario, load
from .twin.flight import Flight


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
        render_mode: str | None = None,
    ) -> None:
        self.sc = scenario if isinstance(scenario, Scenario) else load(scenario)
        mm = self.sc.uavs.count
        k = mm if physical_space else int(physical)
        if not 0 <= k <= mm:
            raise ValueError(f"physical must be in [0, {mm}] for scenario {self.sc.name!r}, got {physical}")
        self.physical = k
        self.physical_space = physical_space
        self.core = BatchedMixedFleet(self.sc, 1, physical=k, delta=0.0 if physical_space else delta, noise_model=noise_model)
        self.delta = self.core.delta
        self.action_space = gym.spaces.Discrete(4**mm)
        self.observation_space = gym.spaces.Box(0.0, 1.0, (2 * mm,), np.float32)
        self.render_mode = render_mode
        self._process = None
        self.fleet: Flight | None = None
        self._lost: str | None = None
        self._seed: int | None = None
        self._restarted = False
        if backend not in ("mavlink", "ideal"):
            raise ValueError(f"backend must be 'mavlink' or 'ideal', got {backend!r}")
        if k and backend == "mavlink":
            if vehicles is None and not launch:
                raise ValueError(f"{k} physical UAV(s) need vehicles=[{k} URLs] (and clock= for lockstep) or launch=True")
            if launch:
                from .fleet_process import FleetProcess

                self._process = FleetProcess(k, "--lockstep", *(["--signing-key", signing_key_file] if signing_key_file else []))
                vehicles, clock = self._process.urls, self._process.clock_url
            if len(vehicles) != k:
                raise ValueError(f"physical={k} but {len(vehicles)} vehicle URL(s) given")
            try:
                self.fleet = Flight(self.sc, list(vehicles), clock, log_dir=log_dir, signing_key_file=signing_key_file)
            except BaseException:
                self.close()
                raise

    def _fly(self, current: np.ndarray, intended: np.ndarray) -> np.ndarray:
        return self.fleet.fly(intended[0])[None]

    # -- Gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None or self._seed is None:
            self._seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**62))
            self.core.reset([self._seed])
        elif not self._restarted:  # (after a time limit the core has already moved on)
            self.core.next_episode(np.ones(1, dtype=bool))
        self._restarted = False
        self._lost = None
        if self.fleet is not None:
            try:
                self.fleet.home()
            except LinkError as exc:
                self._lost = str(exc)
        return observe(self.core.xy, self.sc)[0], self._info(None)

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
        if self._lost is not None:
            raise RuntimeError(f"the episode ended with a lost vehicle ({self._lost}); call reset()")
        try:
            out = self.core.step(np.array([action]), physical=self._fly if self.fleet else None)
        except LinkError as exc:  # a lost vehicle, or a lockstep clock that stopped answering
            self._lost = str(exc)
            obs = observe(self.core.xy, self.sc)[0]
            return obs, 0.0, False, True, self._info(None)
        obs = out.final_obs[0]
        truncated = bool(out.truncated[0])
        self._restarted = truncated  # the core auto-resets; reset() must not do it twice
        return obs, float(out.reward[0]), False, truncated, self._info(out)

    def _info(self, out) -> dict[str, Any]:
        info: dict[str, Any] = {
            "sum_rate": float(out.sum_rate[0]) if out is not None else float("nan"),
            "uav_rates": out.per_uav[0].copy() if out is not None else np.zeros(self.sc.uavs.count),
            "slot": int(self.core.slot[0]) if out is None or not out.truncated[0] else self.sc.episode.slots,
            "physical": self.physical,
            "traffic_bytes": self.fleet.traffic_bytes() if self.fleet else 0,
            "energy_j": self.fleet.energy_j() if self.fleet else 0.0,
        }
        if self._lost is not None:
            info["lost"] = self._lost
        return info

    def traffic(self) -> list[dict]:
        """Per physical vehicle: bytes and messages each way, by type, and sequence-gap loss."""
        return self.fleet.traffic() if self.fleet else []

    def close(self) -> None:
        if self.fleet is not None:
            self.fleet.close()
            self.fleet = None
        if self._process is not None:
            self._process.stop()
            self._process = None
