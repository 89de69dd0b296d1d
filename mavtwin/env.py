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
the ideal rule, noiselessly: what ``BatchedMixedFleet`` does, and no MAVLink.

**Reset**: every UAV starts at the hangar; physical ones are flown back to it. ``seed``
keys the twin's noise stream. ``reset()`` without a seed starts the next episode of the
same stream, which is how ``BatchedMixedFleet`` auto-resets, so both give identical numbers.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .batched_env import BatchedMixedFleet, observe
from .link.session import LinkError, SessionConfig
from .scenario import Scenario, load
from .twin.fleet import PhysicalFleet
from sim_vehicles.mav import mavlink as m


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
        self.fleet: PhysicalFleet | None = None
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

                self._process = FleetProcess(k, "--lockstep")
                vehicles, clock = self._process.urls, f"udpout:127.0.0.1:{self._process.clock_port}"
            if len(vehicles) != k:
                raise ValueError(f"physical={k} but {len(vehicles)} vehicle URL(s) given")
            tau = self.sc.episode.tau_s
            lockstep = clock is not None
            pos_hz = 1.0 / tau if lockstep else 4.0 / tau
            cfg = SessionConfig(
                takeoff_alt_m=self.sc.uavs.height_m,
                streams_hz=(
                    (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, pos_hz),
                    (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.2 / tau),
                    (m.MAVLINK_MSG_ID_BATTERY_STATUS, 0.2 / tau),
                ),
            )
            try:
                self.fleet = PhysicalFleet(list(vehicles), clock, cfg, tau_s=tau)
                self.fleet.bring_up()
            except BaseException:
                self.close()
                raise

    # -- physical UAVs -----------------------------------------------------------------------
    def _mirrored_xy(self) -> np.ndarray:
        hx, hy = self.sc.uavs.hangar_xy_m
        return np.array([[hx + mir.ned[1], hy + mir.ned[0]] for mir in self.fleet.mirrors])

    def _fly(self, current: np.ndarray, intended: np.ndarray) -> np.ndarray:
        """Send each physical UAV toward its intended position for one slot; where is it now?"""
        tau, v = self.sc.episode.tau_s, self.sc.uavs.speed_mps
        here = self._mirrored_xy()
        vel = (intended[0] - here) / tau
        speed = np.linalg.norm(vel, axis=1, keepdims=True)
        vel = np.where(speed > v, vel * v / np.maximum(speed, 1e-9), vel)
        # NED: north = y, east = x; down corrects toward the scenario height (P-law, <= 1 m/s)
        h = self.sc.uavs.height_m
        vd = [float(np.clip(-h - mir.ned[2], -1.0, 1.0)) for mir in self.fleet.mirrors]
        self.fleet.step([(float(vy), float(vx), d) for (vx, vy), d in zip(vel, vd)])
        return self._mirrored_xy()[None]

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
                self.fleet.align_streams()  # before homing, which then advances whole slots
                self.fleet.go_home(self.sc.uavs.height_m)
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
        return [s.traffic.as_dict() for s in self.fleet.sessions] if self.fleet else []

    def close(self) -> None:
        if self.fleet is not None:
            self.fleet.close()
            self.fleet = None
        if self._process is not None:
            self._process.stop()
            self._process = None
