"""Scenarios: typed, validated constants of one experiment, loaded from TOML.

``load("paper")`` reads the packaged ``scenarios/paper.toml``; any other argument is a path.
A bad value raises ``ScenarioError`` naming the key, e.g. ``channel.theta``.

A file may start from another with a top-level ``base = "paper"`` (a packaged name, or a
path relative to the file) and list only what differs, so a variant such as ``paper-m8``
cannot drift from the paper's constants.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from importlib import resources
from pathlib import Path

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.model import mobility
from sim_vehicles.wire import user_layout
from sim_vehicles.wire.errors import BadValue
from sim_vehicles.wire.scenario_file import ScenarioFileError, read_tables, resolve

NOISE_MODELS = ("per_pair", "reward")
OBJECTIVES = ("sum", "proportional-fair", "worst-user")
PHYSICAL_RATES = ("model", "reported")
REPORT_FORMATS = ("compact", "float")
BEHIND_THE_WIRE = "world"
"""The section the twin never reads: the true radio world, for the simulator (and the
in-process stand-in for the vehicles) alone. The twin notes only that it is there."""


class ScenarioError(ConfigError):
    """A scenario file or value is wrong; the message names the key."""


@dataclass(frozen=True)
class Users:
    count: int = 100
    seed: int = 0
    layout: str = "uniform"
    """"uniform", or "hotspots" (``sim_vehicles/wire/user_layout.py``: the rule both sides share)."""
    hotspots: int = 0
    """Hotspot centres (layout "hotspots")."""
    spread_m: float = 0.0
    """Each hotspot's Gaussian spread per axis, m."""
    share_uniform: float = 0.0
    """The share of users spread uniformly over the area instead (layout "hotspots")."""
    positions: str = ""
    """A CSV of the users (x_m,y_m[,weight]), relative to the scenario file; the count is its rows'."""


@dataclass(frozen=True)
class Mobility:
    """``[users.mobility]``: how the users move within an episode (``mavtwin/model/mobility.py``)."""

    model: str = "static"
    """"static" (they stand where the layout puts them), or "random-waypoint"."""
    speed_mps: float = 1.5
    """Walking speed, m/s."""
    pause_s: float = 0.0
    """Pause at each waypoint, s."""
    seed: int = 0
    """The waypoints' draw (with the episode's number)."""
    known: str = "every-slot"
    """What the twin knows: "every-slot" (where they are), or "episode-start" (where they stood
    when the episode began: its virtual UAVs rate them there; the physical UAVs measure)."""


@dataclass(frozen=True)
class Uavs:
    count: int = 4
    height_m: float = 5.0
    speed_mps: float = 8.0
    hangar_xy_m: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class Area:
    width_m: float = 200.0
    height_m: float = 200.0


@dataclass(frozen=True)
class Channel:
    bandwidth_hz: float = 1e6
    g0_db: float = -40.0
    l0_m: float = 1.0
    theta: float = 2.0
    power_w: float = 0.1
    noise_dbm_per_hz: float = -174.0

    @property
    def snr_at_l0(self) -> float:
        """g0 * p / sigma^2 with sigma^2 = density x B: the SNR at the reference distance."""
        noise_w = 10 ** ((self.noise_dbm_per_hz - 30) / 10) * self.bandwidth_hz
        return 10 ** (self.g0_db / 10) * self.power_w / noise_w


@dataclass(frozen=True)
class Episode:
    slots: int = 50
    tau_s: float = 1.0


@dataclass(frozen=True)
class Twin:
    noise_model: str = "per_pair"
    delta: float = 0.8
    physical_rates: str = "model"
    """Where a physical UAV's rates come from: "model", the paper's assumption (the twin's
    channel at the UAV's mirrored position: the model is the truth), or "reported", what the
    UAV measured and reported over MAVLink (the world behind the wire)."""
    report_format: str = "compact"
    """How a reporting UAV sends its rates: "compact", quantized in one TUNNEL frame (4 bits a
    rate by default, about 81 B at 100 users), or "float", float32 in DEBUG_FLOAT_ARRAY chunks
    (about 482 B at 100 users). The twin asks for it; a vehicle answers in what was asked."""
    report_every: int = 1
    """Slots per rate report (a reporting UAV's radio budget): on the slots between, the twin's
    calibrated model stands in for a physical UAV's rates, and calibration sees only reports."""


@dataclass(frozen=True)
class Costs:
    eta: float = 1.0
    alpha: float = 100.0
    beta: float = -1.0
    zeta: float = 50.0
    per_kbyte: float = 0.01
    per_kjoule: float = 0.05


@dataclass(frozen=True)
class Reward:
    objective: str = "sum"
    """What the agent maximises, as a per-slot increment (``mavtwin/model/objectives.py``):
    "sum", the users' weighted sum rate (the paper's R where every weight is 1);
    "proportional-fair", the weighted sum of log(1 + mean rate / ``rate_floor``) over the
    episode; "worst-user", the worst user's mean rate over the episode."""
    rate_floor: float = 0.01
    """Proportional fair's rate scale, bit/s/Hz: log(1 + mean / floor), so a user served
    nothing counts 0, not minus infinity."""


SECTIONS = {"users": Users, "uavs": Uavs, "area": Area, "channel": Channel, "episode": Episode, "twin": Twin, "costs": Costs,
            "reward": Reward, "mobility": Mobility}
"""Every table of a scenario; ``mobility`` is written ``[users.mobility]`` in the file."""


@dataclass(frozen=True)
class Scenario:
    name: str
    users: Users
    uavs: Uavs
    area: Area
    channel: Channel
    episode: Episode
    twin: Twin
    costs: Costs
    reward: Reward = Reward()
    mobility: Mobility = Mobility()
    source: Path | None = field(default=None, compare=False)
    """The file it was read from (None: built in code); the simulator reads its ``[world]``."""
    has_world: bool = field(default=False, compare=False)
    """The file has a ``[world]`` section (which the twin never reads)."""
    users_xy: tuple = ()
    """The users of a ``positions`` file, read once at load ((x, y) pairs, m); empty otherwise."""
    users_w: tuple = ()
    """Their weights (the file's ``weight`` column); empty where every weight is 1."""

    def user_weights(self) -> np.ndarray | None:
        """(N,) each user's weight in the reward, or None where all are 1 (the unweighted sum)."""
        return np.array(self.users_w, dtype=float) if self.users_w else None

    @property
    def plain_reward(self) -> bool:
        """The paper's reward: the unweighted sum rate (rewards computed as before, to the bit)."""
        return self.reward.objective == "sum" and not self.users_w

    @property
    def moving(self) -> bool:
        """The users move within an episode."""
        return self.mobility.model != "static"

    @property
    def has_static_bound(self) -> bool:
        """The static placement bounds what the agent maximises: the unweighted sum rate of
        users who stand still. Else the figures set a policy against a reference, not a bound."""
        return self.plain_reward and not self.moving

    def user_xy(self) -> np.ndarray:
        """(N, 2) user positions in metres: the layout's, or the file's."""
        if self.users_xy:
            return np.array(self.users_xy, dtype=float)
        return user_layout.layout(asdict(self.users), self.size_m)

    @property
    def hangar(self) -> np.ndarray:
        """The hangar, (2,) metres in the plane: where every UAV starts an episode."""
        return np.asarray(self.uavs.hangar_xy_m, dtype=float)

    def hangar_tiles(self, *lead: int) -> np.ndarray:
        """Every UAV at the hangar: (*lead, M, 2)."""
        return np.tile(self.hangar, (*lead, self.uavs.count, 1))

    @property
    def size_m(self) -> tuple[float, float]:
        """The area's (width, height): x spans [0, width], y [0, height]."""
        return (self.area.width_m, self.area.height_m)

    @property
    def far_corner_m(self) -> float:
        """The distance from the hangar to the area's farthest corner: the farthest a UAV is from home."""
        w, h = self.size_m
        corners = np.array([(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)]) - self.hangar
        return float(np.hypot(corners[:, 0], corners[:, 1]).max())

    @property
    def step_m(self) -> float:
        return self.uavs.speed_mps * self.episode.tau_s

    def replace(self, **sections) -> Scenario:
        """A copy with whole sections or ``section__field`` values replaced (validated). It has
        no ``source``: its world, if any, cannot be read from a file it no longer matches."""
        from dataclasses import replace as dc_replace

        parts = {k: getattr(self, k) for k in SECTIONS}
        for key, value in sections.items():
            sec, _, fld = key.partition("__")
            if sec not in SECTIONS:
                raise ScenarioError(f"unknown section {sec!r}")
            parts[sec] = dc_replace(parts[sec], **{fld: value}) if fld else value
        # no longer the file's content: a world behind the wire, read from the file, would not match it
        # a users file's rows stay unless [users] itself is replaced (then its own layout says)
        kept = not any(k.partition("__")[0] == "users" for k in sections)
        s = Scenario(self.name, **parts, source=None, has_world=self.has_world, users_xy=self.users_xy if kept else (),
                     users_w=self.users_w if kept else ())
        validate(s)
        return s


def _coerce(section: str, key: str, value, default):
    where = f"{section}.{key}"
    if isinstance(default, bool) or isinstance(value, bool):
        raise ScenarioError(f"{where}: booleans are not accepted here")
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ScenarioError(f"{where}: expected a list of {len(default)} numbers, got {value!r}")
        return tuple(_coerce(section, key, v, d) for v, d in zip(value, default))
    if isinstance(default, int):
        if not isinstance(value, int):
            raise ScenarioError(f"{where}: expected an integer, got {value!r}")
        return value
    if isinstance(default, float):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScenarioError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if not isinstance(value, type(default)):
        raise ScenarioError(f"{where}: expected {type(default).__name__}, got {value!r}")
    return value


def _check(cond: bool, key: str, why: str) -> None:
    if not cond:
        raise ScenarioError(f"{key}: {why}")


def validate(s: Scenario) -> None:
    _check(1 <= s.users.count <= 100_000, "users.count", "must be in [1, 100000]")
    _check(s.users.layout in user_layout.LAYOUTS, "users.layout", f"must be one of {user_layout.LAYOUTS}")
    if s.users.layout == "hotspots":
        _check(1 <= s.users.hotspots <= s.users.count, "users.hotspots", "must be in [1, users.count] for layout 'hotspots'")
        _check(s.users.spread_m > 0, "users.spread_m", "must be positive for layout 'hotspots'")
    else:
        _check(s.users.hotspots == 0 and s.users.spread_m == 0, "users.hotspots", "only layout 'hotspots' takes hotspots and spread_m")
    _check(0 <= s.users.share_uniform <= 1, "users.share_uniform", "must be in [0, 1]")
    _check(1 <= s.uavs.count <= 1000, "uavs.count", "must be in [1, 1000]")
    _check(s.uavs.height_m > 0, "uavs.height_m", "must be positive")
    _check(s.uavs.speed_mps > 0, "uavs.speed_mps", "must be positive")
    _check(s.area.width_m > 0, "area.width_m", "must be positive")
    _check(s.area.height_m > 0, "area.height_m", "must be positive")
    hx, hy = s.uavs.hangar_xy_m
    _check(0 <= hx <= s.area.width_m and 0 <= hy <= s.area.height_m, "uavs.hangar_xy_m", "must lie inside the area")
    _check(s.channel.bandwidth_hz > 0, "channel.bandwidth_hz", "must be positive")
    _check(s.channel.l0_m > 0, "channel.l0_m", "must be positive")
    _check(s.channel.theta > 0, "channel.theta", "must be positive")
    _check(s.channel.power_w > 0, "channel.power_w", "must be positive")
    _check(1 <= s.episode.slots <= 100_000, "episode.slots", "must be in [1, 100000]")
    _check(0 < s.episode.tau_s <= 60, "episode.tau_s", "must be in (0, 60] s")
    _check(s.twin.noise_model in NOISE_MODELS, "twin.noise_model", f"must be one of {NOISE_MODELS}")
    _check(s.twin.delta >= 0, "twin.delta", "is a variance: must be >= 0")
    _check(s.twin.physical_rates in PHYSICAL_RATES, "twin.physical_rates", f"must be one of {PHYSICAL_RATES}")
    _check(s.twin.report_format in REPORT_FORMATS, "twin.report_format", f"must be one of {REPORT_FORMATS}")
    _check(type(s.twin.report_every) is int and 1 <= s.twin.report_every <= s.episode.slots, "twin.report_every",
           "must be a whole number of slots in [1, episode.slots]")
    _check(not s.has_world or s.twin.physical_rates == "reported", "twin.physical_rates",
           "the scenario has a [world] section, which a twin that takes its rates from its model never sees: "
           "set physical_rates = \"reported\"")
    _check(s.costs.beta < 0, "costs.beta", "must be < 0 (a noisier twin is cheaper)")
    for k in ("eta", "alpha", "zeta", "per_kbyte", "per_kjoule"):
        _check(getattr(s.costs, k) >= 0, f"costs.{k}", "must be >= 0")
    _check(s.reward.objective in OBJECTIVES, "reward.objective", f"must be one of {OBJECTIVES}")
    _check(s.reward.rate_floor > 0, "reward.rate_floor", "must be > 0 bit/s/Hz")
    mob = s.mobility
    _check(mob.model in mobility.MODELS, "users.mobility.model", f"must be one of {mobility.MODELS}")
    _check(mob.speed_mps > 0, "users.mobility.speed_mps", "must be positive")
    _check(mob.pause_s >= 0, "users.mobility.pause_s", "must be >= 0")
    _check(mob.known in mobility.KNOWN, "users.mobility.known", f"must be one of {mobility.KNOWN}")
    _check(not s.moving or s.twin.physical_rates == "model", "users.mobility.model",
           "moving users need twin.physical_rates = \"model\": the world behind the wire keeps no episode clock to move them by")
    _check(not s.moving or mob.known == "every-slot" or s.twin.noise_model == "per_pair", "users.mobility.known",
           "\"episode-start\" rates each user from each UAV apart: set twin.noise_model = \"per_pair\"")
    _check(s.plain_reward or s.twin.noise_model == "per_pair", "reward.objective",
           "a weighted or fair objective needs each user's rate in the twin's view: set twin.noise_model = \"per_pair\" "
           "(the \"reward\" model's noise is on the sum alone)")


def from_dict(name: str, data: dict, source: Path | None = None) -> Scenario:
    """Every section but ``[world]``, validated; of ``[world]`` only its presence is kept."""
    has_world = BEHIND_THE_WIRE in data
    if "mobility" in data:
        raise ScenarioError("mobility: write it as [users.mobility]")
    data = {k: v for k, v in data.items() if k != BEHIND_THE_WIRE}
    if isinstance(data.get("users"), dict) and "mobility" in data["users"]:
        users = dict(data["users"])
        data = {**data, "users": users, "mobility": users.pop("mobility")}
    unknown = set(data) - set(SECTIONS)
    if unknown:
        raise ScenarioError(f"unknown section(s): {', '.join(sorted(unknown))}")
    parts = {}
    for sec, cls in SECTIONS.items():
        raw = data.get(sec, {})
        where = "users.mobility" if sec == "mobility" else sec
        if not isinstance(raw, dict):
            raise ScenarioError(f"{where}: expected a table")
        known = {f.name: f for f in fields(cls)}
        extra = set(raw) - set(known)
        if extra:
            raise ScenarioError(f"{where}.{sorted(extra)[0]}: unknown key")
        defaults = cls()
        parts[sec] = cls(**{k: _coerce(where, k, v, getattr(defaults, k)) for k, v in raw.items()})
    xy: tuple = ()
    wt: tuple = ()
    users = parts["users"]
    if users.positions:
        if users.layout != "uniform":  # (the count is the file's rows, whatever a base scenario says)
            raise ScenarioError("users.positions: a users file is its own layout: leave users.layout out")
        try:
            rows, w = user_layout.read_users(Path(users.positions), (parts["area"].width_m, parts["area"].height_m))
        except BadValue as exc:
            raise ScenarioError(str(exc)) from None
        xy = tuple(map(tuple, rows.tolist()))
        wt = tuple(w.tolist()) if (w != 1.0).any() else ()
        parts["users"] = replace(users, count=len(xy))
    s = Scenario(name, **parts, source=source, has_world=has_world, users_xy=xy, users_w=wt)
    validate(s)
    return s


def packaged_dir() -> Path:
    """The folder of the packaged scenarios (``mavtwin/scenarios``)."""
    return Path(str(resources.files("mavtwin.scenarios")))


def _read(name_or_path: str | Path) -> tuple[str, dict, Path]:
    """(name, tables with any base merged in, the file) of a packaged scenario or a TOML file."""
    try:
        path = resolve(name_or_path, packaged_dir())
        name, tables = read_tables(path, packaged_dir())
    except ScenarioFileError as exc:
        raise ScenarioError(str(exc)) from None
    return name, tables, path


def load(name_or_path: str | Path = "paper") -> Scenario:
    """A packaged scenario by name, or a TOML file by path (its ``base`` merged in)."""
    name, tables, path = _read(name_or_path)
    return from_dict(name, tables, source=path.resolve())
