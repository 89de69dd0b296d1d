"""Where the users stand: the one layout rule that the twin and the world behind the wire both
apply to a scenario's ``[users]`` table, so every user is in the same spot on both sides. Pure
functions; a bad value is a ``BadValue`` that names the key, and the row where there is one.

Layouts (``layout``):

- ``"uniform"`` (the default): ``count`` users uniform over the area, drawn from ``seed``.
- ``"hotspots"``: ``hotspots`` centres uniform over the area, then each user either uniform
  over the area (with probability ``share_uniform``, default 0) or about a centre picked
  uniformly, with a Gaussian of ``spread_m`` per axis, drawn again until it lies inside the
  area (at most 64 draws, then clipped to it). Seeded by ``seed``.
- ``positions = "users.csv"``: the users of a file, one a row, columns ``x_m,y_m`` and an
  optional ``weight`` (> 0, default 1: the user's share of the weighted reward, which only
  the twin reads); the count is the rows'. The path is relative to the scenario file that
  names it. Every position must lie inside the area.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .errors import BadValue

LAYOUTS = ("uniform", "hotspots")
MAX_DRAWS = 64


def uniform(count: int, seed: int, size_m: tuple[float, float]) -> np.ndarray:
    """(N, 2) positions uniform over the area, from ``seed``."""
    return np.random.default_rng(seed).uniform((0.0, 0.0), size_m, size=(count, 2))


def hotspots(count: int, seed: int, size_m: tuple[float, float], centres: int, spread_m: float,
             share_uniform: float = 0.0) -> np.ndarray:
    """(N, 2) positions about ``centres`` seeded hotspots (see the module)."""
    rng = np.random.default_rng(seed)
    size = np.asarray(size_m, dtype=float)
    mid = rng.uniform((0.0, 0.0), size, size=(centres, 2))
    which = rng.integers(0, centres, size=count)
    spread_out = rng.random(count) < share_uniform
    xy = np.empty((count, 2))
    for i in range(count):
        if spread_out[i]:
            xy[i] = rng.uniform((0.0, 0.0), size)
            continue
        for _ in range(MAX_DRAWS):
            p = mid[which[i]] + rng.normal(0.0, spread_m, 2)
            if (p >= 0).all() and (p <= size).all():
                break
        xy[i] = np.clip(p, 0.0, size)
    return xy


def from_file(path: Path, size_m: tuple[float, float]) -> np.ndarray:
    """(N, 2) positions of a users file; ``BadValue`` naming the file, the row and the column."""
    return read_users(path, size_m)[0]


def read_users(path: Path, size_m: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """((N, 2) positions, (N,) weights) of a users file (weights 1 without the column)."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise BadValue(f"users.positions: cannot read {path}: {exc.strerror}") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows or [c.strip() for c in rows[0][:2]] != ["x_m", "y_m"]:
        raise BadValue(f"users.positions: {path.name}: the first row must name the columns x_m,y_m (and optionally weight)")
    head = [c.strip() for c in rows[0]]
    if head not in (["x_m", "y_m"], ["x_m", "y_m", "weight"]):
        raise BadValue(f"users.positions: {path.name}: columns {','.join(head)}: only x_m,y_m and an optional weight")
    body = [r for r in rows[1:] if any(c.strip() for c in r)]
    if not body:
        raise BadValue(f"users.positions: {path.name}: no users (a row each after the header)")
    xy, w = np.empty((len(body), 2)), np.ones(len(body))
    for i, row in enumerate(body, 2):
        if len(row) != len(head):
            raise BadValue(f"users.positions: {path.name} row {i}: {len(row)} values where the header has {len(head)}")
        vals = []
        for col, cell in zip(head, row):
            try:
                v = float(cell)
            except ValueError:
                raise BadValue(f"users.positions: {path.name} row {i}, {col}: {cell.strip()!r} is not a number") from None
            if not math.isfinite(v):
                raise BadValue(f"users.positions: {path.name} row {i}, {col}: {cell.strip()} is not finite")
            vals.append(v)
        x, y = vals[0], vals[1]
        if not (0 <= x <= size_m[0] and 0 <= y <= size_m[1]):
            raise BadValue(f"users.positions: {path.name} row {i}: ({x:g}, {y:g}) m lies outside the area "
                           f"[0, {size_m[0]:g}] x [0, {size_m[1]:g}] m")
        if len(vals) == 3 and vals[2] <= 0:
            raise BadValue(f"users.positions: {path.name} row {i}, weight: {vals[2]:g} must be > 0")
        xy[i - 2] = (x, y)
        if len(vals) == 3:
            w[i - 2] = vals[2]
    return xy, w


def layout(users: dict, size_m: tuple[float, float]) -> np.ndarray:
    """(N, 2) positions for a ``[users]`` table (``positions`` already made absolute by the
    scenario reader). The table's values are checked by the twin's own validation first;
    here only what the rule needs."""
    if users.get("positions"):
        return from_file(Path(users["positions"]), size_m)
    count, seed = int(users.get("count", 100)), int(users.get("seed", 0))
    kind = users.get("layout", "uniform")
    if kind == "hotspots":
        return hotspots(count, seed, size_m, int(users.get("hotspots", 1)), float(users.get("spread_m", 1.0)),
                        float(users.get("share_uniform", 0.0)))
    if kind != "uniform":
        raise BadValue(f"users.layout: {kind!r} is not a layout (one of {', '.join(LAYOUTS)})")
    return uniform(count, seed, size_m)
