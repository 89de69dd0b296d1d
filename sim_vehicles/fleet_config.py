"""A hosted fleet's settings, checked when made: one typed place for what ``sim-vehicles``'s
flags and in-process callers (tests, benchmarks) can set."""

from __future__ import annotations

from dataclasses import dataclass, field

from .geo import Home
from .impair import Impairment
from .modes import FLAVOURS
from .params import FLAVOUR_SPECS
from .wire.errors import BadValue
from .wire.spin_wait import check_spin_us, default_spin_us

FLEET_SIZE = 250
"""Vehicles per system-id space (1..250; 255 is the ground station's)."""
MAX_VEHICLES = 4000


@dataclass(frozen=True)
class FleetConfig:
    count: int = 4
    """Number of vehicles; vehicle k (1..count) has system id (k-1) % 250 + 1 of fleet (k-1) // 250."""
    host: str = "127.0.0.1"
    """Address every vehicle socket binds."""
    base_port: int = 14560
    """Vehicle k listens on base_port + k - 1."""
    outs: tuple[tuple[str, int], ...] = ()
    """Addresses every vehicle streams to unasked (SITL's --out)."""
    speedup: float = 1.0
    lockstep: bool = False
    clock_port: int | None = None
    """Port of the simulator component in lockstep; default base_port - 1."""
    seed: int = 0
    flavour: str = "ardupilot"
    """Which autopilot the vehicles answer as; a comma list is cycled over them ("ardupilot,px4":
    odd system ids ArduPilot, even ones PX4), so one fleet, one lockstep clock, can mix them."""
    home: Home = field(default_factory=Home)
    params: tuple[tuple[str, float], ...] = ()
    """Parameter overrides applied to every vehicle."""
    log_dir: str | None = None
    """Record every vehicle's frames, both ways, to ``log_dir/vehicle-<sysid>.tlog``."""
    impair: Impairment = field(default_factory=Impairment)
    """A lossy link on every vehicle socket, both ways (the lockstep clock stays clean)."""
    allow_sysids: tuple[int, ...] | None = None
    """Only these ground-station system ids may fly the vehicles; None: whoever armed each."""
    signing_key: bytes | None = field(default=None, repr=False)
    """MAVLink 2 signing: accept only frames signed with this key, and sign every frame."""
    world: str | None = None
    """A scenario file (or packaged scenario name) whose radio world the vehicles measure and
    report (``sim_vehicles.world``); None: no payload, no rate reports."""
    spin_us: int | None = None
    """Lockstep: poll the sockets this long before sleeping (``wire.spin_wait``); None:
    ``MAVTWIN_SPIN_US``, else 1000; 0: sleep at once. Free-running fleets always sleep."""

    @property
    def flavours(self) -> list[str]:
        return self.flavour.split(",")

    def flavour_of(self, sysid: int) -> str:
        return self.flavours[(sysid - 1) % len(self.flavours)]

    @staticmethod
    def placed(k: int) -> tuple[int, int]:
        """(fleet, system id) of vehicle k (1-based)."""
        return (k - 1) // FLEET_SIZE, (k - 1) % FLEET_SIZE + 1

    def __post_init__(self) -> None:
        if not 1 <= self.count <= MAX_VEHICLES:
            raise BadValue(f"count must be in [1, {MAX_VEHICLES}] (fleets of {FLEET_SIZE} system ids), got {self.count}")
        for name in self.flavours:
            if name not in FLAVOURS:
                raise BadValue(f"flavour must be one of {sorted(FLAVOURS)} (or a comma list of them), got {self.flavour!r}")
            known = {spec.name for spec in FLAVOUR_SPECS[name]}
            if foreign := sorted(n for n, _ in self.params if n not in known):
                raise BadValue(f"{', '.join(foreign)}: not a parameter of the {name} flavour")
        if not 1 <= self.base_port <= 65535 - self.count + 1:
            raise BadValue(f"base port {self.base_port} leaves no room for {self.count} vehicles")
        if self.lockstep and not 1 <= self.resolved_clock_port <= 65535:
            raise BadValue(f"clock port {self.resolved_clock_port} is not a valid port")
        if not self.speedup > 0:
            raise BadValue(f"speedup must be positive, got {self.speedup}")
        if self.spin_us is not None:
            check_spin_us(self.spin_us)
        if self.allow_sysids is not None and not all(1 <= k <= 255 for k in self.allow_sysids):
            raise BadValue(f"allowed system ids must be in [1, 255], got {list(self.allow_sysids)}")

    @property
    def resolved_spin_us(self) -> int:
        """The poll the fleet's loop makes before it sleeps: none unless in lockstep."""
        if not self.lockstep:
            return 0
        return self.spin_us if self.spin_us is not None else default_spin_us()

    @property
    def resolved_clock_port(self) -> int:
        return self.clock_port if self.clock_port is not None else self.base_port - 1
