"""The physical UAVs of the training worlds, as MAVLink vehicles: the one object that owns them.

It launches a ``sim-vehicles --lockstep`` fleet when no vehicle URLs are given (and
relaunches it on the same ports if it dies), brings the vehicles up, flies them slot by slot
toward the positions the ideal heading rule intends, and keeps their measured costs. It is
also the one place where the scenario's plane meets a vehicle's NED frame (``model.plane``).

World w's K physical UAVs are vehicles ``w*K .. w*K+K-1``, world-major.
"""

from __future__ import annotations

import sys
from typing import Callable

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.link.session import LinkError, SessionConfig
from mavtwin.model.plane import ned_to_plane, plane_to_ne
from mavtwin.model.scenario import Scenario
from mavtwin.twin.battery_reserve import episode_model_j, home_reserve_j, swaps_due
from mavtwin.twin.fence import fence_for
from mavtwin.twin.fleet import PhysicalFleet
from sim_vehicles.wire import compact_report
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import RATES
from sim_vehicles.wire.signing import read_key


class PackLow(LinkError):
    """A physical vehicle's pack fell below the reserve mid-episode: the episode ends, and the
    homing that follows swaps it."""


def session_config(sc: Scenario) -> SessionConfig:
    """Streams the twin needs, at one sync rate however the vehicles run (lockstep or
    free-running): a position sample per slot, on its end; position and battery every 5 slots
    (and the battery at each cost-phase boundary, asked for then)."""
    tau = sc.episode.tau_s
    return SessionConfig(
        takeoff_alt_m=sc.uavs.height_m,
        fence=fence_for(sc),
        report_users=sc.users.count if sc.twin.physical_rates == "reported" else 0,
        report_msg=compact_report.REPORT if sc.twin.report_format == "compact" else RATES,
        report_every=sc.twin.report_every,
        streams_hz=(
            (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1.0 / tau),
            (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.2 / tau),
            (m.MAVLINK_MSG_ID_BATTERY_STATUS, 0.2 / tau),
        ),
    )


def world_args(sc: Scenario) -> list[str]:
    """The simulator's flags that make its vehicles measure the scenario's world (a path the
    simulator reads itself: the twin never opens the ``[world]`` section)."""
    if sc.twin.physical_rates != "reported":
        return []
    if sc.source is None:
        raise ConfigError(f"scenario {sc.name}: physical_rates = 'reported' launches vehicles that measure the world of the "
                          "scenario's file, and this one was built in code: load it from a file")
    return ["--world", str(sc.source)]


class PhysicalUAVs:
    """``PhysicalUAVs(sc, worlds, k, vehicles=None, clock=None)``; ``fly(intended)`` per slot."""

    def __init__(self, sc: Scenario, worlds: int, k: int, vehicles: list[str] | None = None, clock: str | None = None,
                 log_dir=None, signing_key_file: str | None = None, swap_s: float = 1800.0,
                 sim_params: tuple[str, ...] = (), say: Callable[[str], None] | None = None) -> None:
        """``swap_s``: how long to wait for a new pack after landing for one (``SwapNeverCame``
        then); ``sim_params``: NAME=VALUE overrides for a fleet it launches; ``say``: where the
        swaps' lines go (stderr)."""
        if worlds < 1 or k < 1:
            raise ConfigError(f"MAVLink worlds need worlds >= 1 and K >= 1, got worlds={worlds}, K={k}")
        self.sc, self.worlds, self.k = sc, worlds, k
        self.hangar = sc.hangar
        self.process = None
        self.swap_s = swap_s
        self.say = say or (lambda line: print(f"mavtwin: {line}", file=sys.stderr, flush=True))
        self.reserve_j = home_reserve_j(sc)
        self._at_home_j: list[float] | None = None
        """Each vehicle's energy reading when it last left home, and the slots flown since:
        what an episode costs, measured."""
        self._slots_flown = 0
        self._launch_args = ["--lockstep", *(["--signing-key", signing_key_file] if signing_key_file else []), *world_args(sc),
                             *(["--param", ",".join(sim_params)] if sim_params else [])]
        if vehicles is None:
            self.process = self._launch()
            vehicles, clock = self.process.urls, self.process.clock_url
        if len(vehicles) != worlds * k:
            self._stop_process()
            raise ConfigError(f"{worlds} MAVLink world(s) x K={k} need {worlds * k} vehicle URL(s), got {len(vehicles)}")
        try:
            key = read_key(signing_key_file) if signing_key_file else None
            self.fleet = PhysicalFleet(list(vehicles), clock, session_config(sc), tau_s=sc.episode.tau_s,
                                       log_dir=log_dir, signing_key=key)
        except BaseException:
            self._stop_process()
            raise
        try:
            self.fleet.bring_up()
        except BaseException:
            self.close(land=False)
            raise

    def _launch(self, base_port: int | None = None):
        from mavtwin.twin.launch import FleetProcess

        return FleetProcess(self.worlds * self.k, *self._launch_args, base_port=base_port)

    # -- flying --------------------------------------------------------------------------------
    def _ned(self) -> np.ndarray:
        """Mirrored NED positions, (W*K, 3)."""
        return np.array([mir.ned for mir in self.fleet.mirrors])

    def xy(self) -> np.ndarray:
        """Mirrored positions in the scenario's plane, (W, K, 2)."""
        return ned_to_plane(self._ned()[:, :2], self.hangar).reshape(self.worlds, self.k, 2)

    def fly(self, intended: np.ndarray) -> np.ndarray:
        """One slot: send each vehicle toward ``intended`` (W, K, 2) at up to v; where is it now?"""
        tau, v, h = self.sc.episode.tau_s, self.sc.uavs.speed_mps, self.sc.uavs.height_m
        ned = self._ned()  # read once: the climb uses the same sample as the heading
        vel = (np.asarray(intended, dtype=float).reshape(-1, 2) - ned_to_plane(ned[:, :2], self.hangar)) / tau
        speed = np.linalg.norm(vel, axis=1, keepdims=True)
        vel = np.where(speed > v, vel * v / np.maximum(speed, 1e-9), vel)
        down = np.clip(-h - ned[:, 2], -1.0, 1.0)  # corrects toward the scenario height (P-law, <= 1 m/s)
        self.fleet.step(np.column_stack([plane_to_ne(vel), down]).tolist())
        self._slots_flown += 1
        low = [s.name for s, left in zip(self.fleet.sessions, self.fleet.pack_left_j()) if left < self.reserve_j]
        if low:  # a pack drained faster than the episodes before it did: home now, not at the episode's end
            raise PackLow(f"{', '.join(low)}: pack below the reserve of {self.reserve_j / 1000:.1f} kJ (enough to come home "
                          "from the area's far corner) mid-episode: the episode ends here, the vehicles fly home for a swap")
        return self.xy()

    def rates(self) -> np.ndarray:
        """The newest rate report of each vehicle, (W, K, N) in bit/s/Hz; a vehicle with none
        yet, and every vehicle on a slot between reports (``twin.report_every``), has NaN (the
        twin's model stands in)."""
        n = self.sc.users.count
        if not self.fleet.sync.report_due:
            return np.full((self.worlds, self.k, n), np.nan)
        rows = [mir.reports.rates if mir.reports is not None and mir.reports.rates is not None else np.full(n, np.nan)
                for mir in self.fleet.mirrors]
        return np.array(rows, dtype=float).reshape(self.worlds, self.k, n)

    def home(self, swaps: bool = True) -> None:
        """Back over the hangar at the scenario's height, streams re-aligned to slot ends; then
        a swap for each pack that cannot fly the next episode and keep the reserve (between
        episodes, so that no transition is lost or counted twice)."""
        self.fleet.align_streams()  # before homing, which then advances whole slots
        self.fleet.go_home(self.sc.uavs.height_m)
        now = [e for _, e in self.fleet.readings()]
        last, flown, slots = self._at_home_j, self._slots_flown, self.sc.episode.slots
        # what the next episode will cost: as measured since the last homing (its own homing included)
        # per slot flown, times an episode's slots (an episode cut short by a loss counts as long); else the power model
        need = ([max(n - b, 0.0) * slots / flown for n, b in zip(now, last)] if last is not None and flown
                else [episode_model_j(self.sc)] * len(now))
        due = swaps_due(self.fleet.pack_left_j(), need, self.reserve_j) if swaps else []
        if due:
            self.fleet.swap_packs(due, [n + self.reserve_j for n in need], self.swap_s, say=self.say)
            self.fleet.align_streams()
            self.fleet.go_home(self.sc.uavs.height_m)
            now = [e for _, e in self.fleet.readings()]
        self._at_home_j, self._slots_flown = now, 0

    def rejoin(self, timeout_s: float, handed_back=None, say=None) -> None:
        """After a loss: relaunch a fleet of ours that died (same ports), then wait for all
        (``handed_back``: the operator's word for taken vehicles, ``LostVehicles.rejoin``)."""
        if self.process is not None and not self.process.alive():
            port = self.process.base_port
            self.process.stop()
            self.process = self._launch(base_port=port)
        self.fleet.rejoin(timeout_s, handed_back, say)
        # what the wait cost (a pilot's hover, a restart) is no slot's: the next need is the power model's
        self._at_home_j, self._slots_flown = None, 0

    # -- what they cost --------------------------------------------------------------------------
    def totals(self) -> tuple[int, float]:
        """Sync traffic (bytes, both ways) and battery energy (J) so far: ``measured()``'s two
        sums, without its per-phase split (the env reports these every step)."""
        readings = self.fleet.readings()
        return sum(b for b, _ in readings), sum(e for _, e in readings)

    def totals_by_world(self) -> tuple[np.ndarray, np.ndarray]:
        """``totals()`` per MAVLink world: bytes (W,) and energy J (W,) of each world's K vehicles."""
        readings = np.array(self.fleet.readings(), dtype=float).reshape(self.worlds, self.k, 2).sum(1)
        return readings[:, 0].astype(np.int64), readings[:, 1]

    def measured(self) -> dict:
        """Sync traffic (bytes, both ways), battery energy (J, since first contact), both split by
        phase, the vehicles whose energy is unknown (no battery sample came) or estimated (they
        report neither counter nor current: from what, by name), and mirror staleness so far."""
        sessions = self.fleet.sessions
        traffic, energy = self.totals()
        staleness = self.fleet.sync.staleness([s.traffic.lost for s in sessions])
        if self.fleet.sync.reports:  # rate-report chunks that made no sense, dropped
            staleness["bad_reports"] = [s.mirror.reports.dropped for s in sessions]
        return {"traffic_bytes": traffic, "energy_j": energy,
                "phases": self.fleet.cost_split(),
                "energy_unreported": [s.name for s in sessions if s.mirror.energy0_j is None],
                "energy_estimated": {s.name: s.mirror.energy_source for s in sessions if s.mirror.energy_estimated},
                "packs": list(self.fleet.packs),
                "staleness": staleness}

    def traffic(self) -> list[dict]:
        """Per vehicle: bytes and messages each way, by type, and sequence-gap loss."""
        return [s.traffic.as_dict() for s in self.fleet.sessions]

    def _stop_process(self) -> None:
        if self.process is not None:
            self.process.stop()
            self.process = None

    def close(self, land: bool = True) -> None:
        try:
            if hasattr(self, "fleet"):
                self.fleet.close(land=land)
        finally:
            self._stop_process()
