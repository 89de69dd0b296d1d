"""The trainer's env: E batched worlds, the K physical UAVs of the first W flown over MAVLink.

Each slot runs the pure core's two phases with the flight in between: the core says where
the ideal heading rule takes every UAV, the first W worlds' physical UAVs fly toward those
positions as MAVLink vehicles, and the core takes the positions their telemetry then gives.
The other E - W worlds move their physical UAVs in-process by the ideal rule: noiseless,
like physical UAVs, but free of the vehicles' limits on acceleration, with no traffic or
energy to measure. With no ``PhysicalUAVs`` every world is in-process.

Where the scenario's physical UAVs report their rates, the MAVLink worlds' come from the
vehicles' reports and the in-process worlds' from the true world (``oracle.truth``), and a
``Calibrator`` scores the twin's model against them every slot and refits it at episode ends.
"""

from __future__ import annotations

import numpy as np

from mavtwin.envs.batched import BatchedMixedFleet, BatchedStep
from mavtwin.envs.physical_space import PhysicalSpace
from mavtwin.model.plane import observe
from mavtwin.model.scenario import Scenario
from mavtwin.twin.calibrator import Calibrator
from mavtwin.twin.physical import PhysicalUAVs


class MixedWorlds:
    def __init__(self, sc: Scenario, n_envs: int, physical: int = 0, delta: float | None = None,
                 noise_model: str | None = None, uavs: PhysicalUAVs | None = None, marginal: bool = False,
                 calibrate: bool = True, calibrate_every: int = 1) -> None:
        self.core = BatchedMixedFleet(sc, n_envs, physical=physical, delta=delta, noise_model=noise_model, marginal=marginal)
        self.sc, self.n_envs, self.physical = sc, n_envs, physical
        self.uavs = uavs
        self.calibrator = Calibrator(sc, calibrate, calibrate_every) if self.core.reported and physical else None
        """Where physical UAVs report rates: the twin scores (and with ``calibrate`` refits) its model."""

    @property
    def physical_space(self) -> PhysicalSpace:
        """Where the trained policy is judged (every UAV physical)."""
        return PhysicalSpace(self.sc)

    def twin_view(self, episodes: int) -> BatchedMixedFleet:
        """``episodes`` worlds as the twin models them (the training K, delta and noise; the
        physical UAVs' rates from its model too, never the truth): snapshot selection's."""
        return BatchedMixedFleet(self.sc, episodes, physical=self.physical, delta=self.core.delta,
                                 noise_model=self.core.noise_model, model_only=True)

    def set_physical(self, k: int) -> None:
        """A K schedule's step, at an episode end: K = ``k`` from the next slot, the others
        virtual on the calibrated model (the calibration is kept). The caller has landed or
        replaced the MAVLink vehicles of the UAVs that became virtual."""
        self.core.set_physical(k)
        self.physical = k

    @property
    def delta(self) -> float:
        return self.core.delta

    @property
    def xy(self) -> np.ndarray:
        return self.core.xy

    def observe(self) -> np.ndarray:
        return observe(self.core.xy, self.sc)

    def reset(self, seeds) -> np.ndarray:
        return self.core.reset(seeds)

    def next_episode(self) -> np.ndarray:
        """Every world starts its next episode (after an interrupted one); its first observation."""
        self.core.next_episode(np.ones(self.n_envs, dtype=bool))
        return self.observe()

    def step(self, headings: np.ndarray) -> BatchedStep:
        """One slot, headings (E, M). ``LinkError`` if a vehicle is lost: nothing changed then."""
        nxt = self.core.intend(headings)
        measured = None
        if self.uavs is not None and self.physical:
            w, k = self.uavs.worlds, self.uavs.k
            nxt[:w, :k] = self.uavs.fly(nxt[:w, :k])
            measured = self.uavs.rates() if self.core.reported else None
        out = self.core.commit(nxt, measured)
        if self.calibrator is not None:
            self.calibrator.observe(self.core.model, *self.core.measured)
        return out

    def episode_end(self) -> dict:
        """At the worlds' episode end: the twin's error over the episode (and its refit model)."""
        if self.calibrator is None:
            return {}
        self.core.model, row = self.calibrator.episode_end(self.core.model)
        return row

    def home(self, swaps: bool = True) -> None:
        """Fly the MAVLink vehicles back over the hangar (the worlds' new episodes start there),
        and with ``swaps`` swap the packs that cannot fly the next episode."""
        if self.uavs is not None:
            self.uavs.home(swaps)

    def totals(self) -> tuple[int, float]:
        """(traffic bytes, energy J) measured so far on the MAVLink vehicles."""
        return self.uavs.totals() if self.uavs is not None else (0, 0.0)

    def totals_by_world(self) -> tuple[np.ndarray, np.ndarray]:
        """``totals()`` per world, (E,) bytes and (E,) J: 0 for the in-process worlds."""
        traffic, energy = np.zeros(self.n_envs, dtype=np.int64), np.zeros(self.n_envs)
        if self.uavs is not None:
            w = self.uavs.worlds
            traffic[:w], energy[:w] = self.uavs.totals_by_world()
        return traffic, energy

    def measured(self) -> dict:
        return self.uavs.measured() if self.uavs is not None else {"traffic_bytes": 0, "energy_j": 0.0, "phases": None, "staleness": None,
                                                                 "energy_unreported": [], "energy_estimated": {}}

    def state(self) -> dict:
        return {**self.core.state(), **({"calibration": self.calibrator.state()} if self.calibrator is not None else {})}

    def load_state(self, st: dict) -> None:
        self.core.load_state(st)
        if self.calibrator is not None and "calibration" in st:
            self.calibrator.load_state(st["calibration"])
            self.core.model = self.calibrator.model()

    def close(self, land: bool = True) -> None:
        """Land and close the vehicles; their measured costs stay readable (the priced period
        ends with the vehicles' ACK of the closing NAV_LAND)."""
        if self.uavs is not None:
            self.uavs.close(land=land)
