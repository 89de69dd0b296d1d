"""Fly physical UAVs slot by slot toward the positions the ideal heading rule intends.

The one place that turns the scenario's plane (x east, y north, metres from the area's
corner) into MAVLink set-points and mirrored telemetry back. The Gymnasium env and the
trainer both fly their physical UAVs through it.
"""

from __future__ import annotations

import numpy as np

from sim_vehicles.mav import mavlink as m
from sim_vehicles.signing import read_key

from ..link.session import SessionConfig
from ..scenario import Scenario
from .fleet import PhysicalFleet


def session_config(sc: Scenario, lockstep: bool) -> SessionConfig:
    """Streams the twin needs: a position sample per slot end (4 a slot free-running, where
    slot ends are not aligned), position and battery every 5 slots."""
    tau = sc.episode.tau_s
    return SessionConfig(
        takeoff_alt_m=sc.uavs.height_m,
        streams_hz=(
            (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, (1.0 if lockstep else 4.0) / tau),
            (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.2 / tau),
            (m.MAVLINK_MSG_ID_BATTERY_STATUS, 0.2 / tau),
        ),
    )


class Flight:
    """``Flight(sc, urls, clock)``: bring the vehicles up, then ``fly(intended_xy)`` per slot."""

    def __init__(self, sc: Scenario, urls: list[str], clock: str | None = None, log_dir=None, log_prefix: str = "vehicle",
                 signing_key_file: str | None = None) -> None:
        self.sc = sc
        key = read_key(signing_key_file) if signing_key_file else None
        self.fleet = PhysicalFleet(list(urls), clock, session_config(sc, clock is not None), tau_s=sc.episode.tau_s,
                                   log_dir=log_dir, log_prefix=log_prefix, signing_key=key)
        try:
            self.fleet.bring_up()
        except BaseException:
            self.fleet.close(land=False)
            raise

    @property
    def count(self) -> int:
        return len(self.fleet.sessions)

    def xy(self) -> np.ndarray:
        """Mirrored positions in the scenario's plane, (n, 2): home is the hangar."""
        hx, hy = self.sc.uavs.hangar_xy_m
        return np.array([[hx + mir.ned[1], hy + mir.ned[0]] for mir in self.fleet.mirrors])

    def fly(self, intended: np.ndarray) -> np.ndarray:
        """One slot: send each vehicle toward ``intended`` (n, 2) at up to v; where is it now?"""
        tau, v, h = self.sc.episode.tau_s, self.sc.uavs.speed_mps, self.sc.uavs.height_m
        vel = (np.asarray(intended, dtype=float) - self.xy()) / tau
        speed = np.linalg.norm(vel, axis=1, keepdims=True)
        vel = np.where(speed > v, vel * v / np.maximum(speed, 1e-9), vel)
        # NED: north = y, east = x; down corrects toward the scenario height (P-law, <= 1 m/s)
        vd = [float(np.clip(-h - mir.ned[2], -1.0, 1.0)) for mir in self.fleet.mirrors]
        self.fleet.step([(float(vy), float(vx), d) for (vx, vy), d in zip(vel, vd)])
        return self.xy()

    def home(self) -> None:
        """Back over the hangar at the scenario's height, streams re-aligned to slot ends."""
        self.fleet.align_streams()  # before homing, which then advances whole slots
        self.fleet.go_home(self.sc.uavs.height_m)

    def traffic_bytes(self) -> int:
        return self.fleet.traffic_bytes()

    def energy_j(self) -> float:
        return self.fleet.energy_j()

    def staleness(self) -> dict:
        return self.fleet.staleness()

    def traffic(self) -> list[dict]:
        """Per vehicle: bytes and messages each way, by type, and sequence-gap loss."""
        return [s.traffic.as_dict() for s in self.fleet.sessions]

    def close(self, land: bool = True) -> None:
        self.fleet.close(land=land)
