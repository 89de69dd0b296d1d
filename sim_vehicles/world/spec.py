"""The ``[world]`` section of a scenario file: how the true radio channel departs from the
twin's model. Typed, validated, one-line errors that name the field (``world.shadowing_db``).

The world also reads what it shares with the twin: the users (``[users]``), the area, the
UAVs' hangar and height, and the channel's constants (``[channel]``), which are the world's
own unless ``[world]`` overrides the exponent or g0. With no ``[world]`` section, or one
that departs in nothing, the world is exactly the paper's channel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from ..wire import user_layout
from ..wire.errors import BadValue
from ..wire.scenario_file import read_tables


class WorldError(BadValue):
    """A ``[world]`` value is wrong; the message names the field."""


@dataclass(frozen=True)
class Blocker:
    """A rectangle (a building, seen from above) that adds ``loss_db`` to every link whose
    line of sight crosses it in the plane."""

    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    loss_db: float


@dataclass(frozen=True)
class WorldSpec:
    theta: float | None = None
    """The world's path-loss exponent (None: the channel's)."""
    g0_db: float | None = None
    """The world's gain at the reference distance, dB (None: the channel's)."""
    shadowing_db: float = 0.0
    """Log-normal shadowing: the standard deviation of each link's loss, dB (0: none)."""
    correlation_m: float = 30.0
    """Shadowing's correlation distance: exp(-d / correlation_m) between two UAV positions."""
    seed: int = 0
    """Seeds the shadowing map and any random user offsets: one map per seed, every run."""
    grid_m: float = 4.0
    """Resolution of the loss maps (bilinear in between)."""
    user_gain_db: tuple[float, ...] = ()
    """Per-user gain offsets, dB, one per user (empty: none)."""
    user_gain_std_db: float = 0.0
    """Or drawn: a N(0, std^2) offset per user, dB, from ``seed``."""
    blockers: tuple[Blocker, ...] = ()


@dataclass(frozen=True)
class Shared:
    """What the world reads of the twin's sections. Its defaults are the twin's own, kept here because
    the world cannot import the twin (tests/test_world.py checks that they agree)."""

    users: int = 100
    users_seed: int = 0
    user_xy: tuple = ()
    """Every user's (x, y), m, by ``wire.user_layout`` (empty: the default uniform layout)."""
    size_m: tuple[float, float] = (200.0, 200.0)
    hangar_xy_m: tuple[float, float] = (0.0, 0.0)
    height_m: float = 5.0
    bandwidth_hz: float = 1e6
    g0_db: float = -40.0
    l0_m: float = 1.0
    theta: float = 2.0
    power_w: float = 0.1
    noise_dbm_per_hz: float = -174.0


def _num(where: str, v, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise WorldError(f"{where}: expected a finite number, got {v!r}")
    if v < lo or v > hi or (lo_open and v == lo):
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        raise WorldError(f"{where}: must be in {rng}, got {v!r}")
    return float(v)


def _blocker(i: int, t) -> Blocker:
    where = f"world.blockers[{i}]"
    if not isinstance(t, dict):
        raise WorldError(f"{where}: expected a table {{xy_m = [x0, y0, x1, y1], loss_db = ...}}, got {t!r}")
    if extra := sorted(set(t) - {"xy_m", "loss_db"}):
        raise WorldError(f"{where}.{extra[0]}: unknown key (a blocker has xy_m and loss_db)")
    xy = t.get("xy_m")
    if not isinstance(xy, list) or len(xy) != 4:
        raise WorldError(f"{where}.xy_m: expected [x0, y0, x1, y1] in m, got {xy!r}")
    x0, y0, x1, y1 = (_num(f"{where}.xy_m", v) for v in xy)
    if not (x0 < x1 and y0 < y1):
        raise WorldError(f"{where}.xy_m: needs x0 < x1 and y0 < y1, got {xy!r}")
    return Blocker(x0, y0, x1, y1, _num(f"{where}.loss_db", t.get("loss_db", math.nan), 0.0, 200.0))


def parse_world(raw: dict, n_users: int) -> WorldSpec:
    """``[world]``'s table -> WorldSpec; every value checked, the first bad one named."""
    if not isinstance(raw, dict):
        raise WorldError("world: expected a table")
    known = {f.name for f in fields(WorldSpec)}
    if extra := sorted(set(raw) - known):
        raise WorldError(f"world.{extra[0]}: unknown key (known: {', '.join(sorted(known))})")
    out: dict = {}
    if "theta" in raw:
        out["theta"] = _num("world.theta", raw["theta"], 0.0, 10.0, lo_open=True)
    if "g0_db" in raw:
        out["g0_db"] = _num("world.g0_db", raw["g0_db"], -200.0, 50.0)
    if "shadowing_db" in raw:
        out["shadowing_db"] = _num("world.shadowing_db", raw["shadowing_db"], 0.0, 40.0)
    if "correlation_m" in raw:
        out["correlation_m"] = _num("world.correlation_m", raw["correlation_m"], 0.0, 1e5, lo_open=True)
    if "grid_m" in raw:
        out["grid_m"] = _num("world.grid_m", raw["grid_m"], 0.5, 100.0)
    if "seed" in raw:
        if isinstance(raw["seed"], bool) or not isinstance(raw["seed"], int):
            raise WorldError(f"world.seed: expected an integer, got {raw['seed']!r}")
        out["seed"] = raw["seed"]
    if "user_gain_std_db" in raw:
        out["user_gain_std_db"] = _num("world.user_gain_std_db", raw["user_gain_std_db"], 0.0, 40.0)
    if "user_gain_db" in raw:
        g = raw["user_gain_db"]
        if not isinstance(g, list) or len(g) != n_users:
            raise WorldError(f"world.user_gain_db: expected a list of {n_users} numbers (one per user), got "
                             f"{len(g) if isinstance(g, list) else repr(g)}")
        out["user_gain_db"] = tuple(_num("world.user_gain_db", v, -100.0, 100.0) for v in g)
    if "blockers" in raw:
        if not isinstance(raw["blockers"], list):
            raise WorldError("world.blockers: expected an array of tables ([[world.blockers]])")
        out["blockers"] = tuple(_blocker(i, t) for i, t in enumerate(raw["blockers"]))
    return WorldSpec(**out)


def _shared(tables: dict) -> Shared:
    """The shared sections' values the world needs (the twin validates them; here only read)."""
    u, a, v, c = (tables.get(k, {}) for k in ("users", "area", "uavs", "channel"))
    d = Shared()
    size = (float(a.get("width_m", d.size_m[0])), float(a.get("height_m", d.size_m[1])))
    xy = user_layout.layout(u, size)
    return Shared(
        users=len(xy), users_seed=int(u.get("seed", d.users_seed)), user_xy=tuple(map(tuple, xy.tolist())),
        size_m=size,
        hangar_xy_m=tuple(float(x) for x in v.get("hangar_xy_m", d.hangar_xy_m)), height_m=float(v.get("height_m", d.height_m)),
        **{k: float(c.get(k, getattr(d, k))) for k in ("bandwidth_hz", "g0_db", "l0_m", "theta", "power_w", "noise_dbm_per_hz")},
    )


@dataclass(frozen=True)
class WorldFile:
    name: str
    spec: WorldSpec
    shared: Shared = field(default_factory=Shared)


def read_world(name_or_path: str | Path, packaged: Path | None = None) -> WorldFile:
    """The world of a scenario file (``[world]`` absent: the paper's channel, no departure)."""
    name, tables = read_tables(name_or_path, packaged)
    shared = _shared(tables)
    return WorldFile(name, parse_world(tables.get("world", {}), shared.users), shared)
