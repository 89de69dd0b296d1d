"""Physical UAVs in batched training: the first W of the E worlds fly theirs over MAVLink.

World w's K physical UAVs are vehicles ``w*K .. w*K+K-1`` of one (lockstep) fleet. Without
vehicle URLs a lockstep ``sim_vehicles`` fleet of W*K is launched and stopped with this
object. The other E-W worlds move their physical UAVs in-process by the ideal heading rule
(the ``ideal`` backend): noiseless, like physical UAVs, but free of the vehicles' limits on
acceleration, and with no traffic or energy to measure.
"""

from __future__ import annotations

import numpy as np

from ..scenario import Scenario
from .flight import Flight


class PhysicalWorlds:
    def __init__(self, sc: Scenario, worlds: int, k: int, vehicles: list[str] | None = None, clock: str | None = None,
                 log_dir=None, signing_key_file: str | None = None) -> None:
        if worlds < 1 or k < 1:
            raise ValueError(f"MAVLink worlds need worlds >= 1 and K >= 1, got worlds={worlds}, K={k}")
        self.worlds, self.k = worlds, k
        self.process = None
        self._launch_args = ["--lockstep", *(["--signing-key", signing_key_file] if signing_key_file else [])]
        if vehicles is None:
            from ..fleet_process import FleetProcess

            self.process = FleetProcess(worlds * k, *self._launch_args)
            vehicles, clock = self.process.urls, self.process.clock_url
        if len(vehicles) != worlds * k:
            raise ValueError(f"{worlds} MAVLink world(s) x K={k} need {worlds * k} vehicle URL(s), got {len(vehicles)}")
        try:
            self.flight = Flight(sc, list(vehicles), clock, log_dir=log_dir, signing_key_file=signing_key_file)
        except BaseException:
            self._stop_process()
            raise

    def hook(self, current: np.ndarray, intended: np.ndarray) -> np.ndarray:
        """``BatchedMixedFleet.step``'s ``physical``: (E, K, 2) intended -> where they are."""
        out = np.array(intended, dtype=float)
        w, k = self.worlds, self.k
        out[:w] = self.flight.fly(out[:w].reshape(w * k, 2)).reshape(w, k, 2)
        return out

    def rejoin(self, timeout_s: float) -> None:
        """After a loss: relaunch a fleet of ours that died (same ports), then wait for all."""
        if self.process is not None and not self.process.alive():
            from ..fleet_process import FleetProcess

            port = self.process.base_port
            self.process.stop()
            self.process = FleetProcess(self.worlds * self.k, *self._launch_args, base_port=port)
        self.flight.fleet.rejoin(timeout_s)

    def home(self) -> None:
        self.flight.home()

    def staleness(self) -> dict:
        return self.flight.staleness()

    def traffic_bytes(self) -> int:
        return self.flight.traffic_bytes()

    def energy_j(self) -> float:
        return self.flight.energy_j()

    def _stop_process(self) -> None:
        if self.process is not None:
            self.process.stop()
            self.process = None

    def close(self, land: bool = True) -> None:
        try:
            self.flight.close(land=land)
        finally:
            self._stop_process()
