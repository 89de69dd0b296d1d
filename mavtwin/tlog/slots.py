"""A logged flight on the scenario's slot grid: positions, per-slot sum rate, transitions.

Slots run on the vehicles' own clock (time_boot_ms), so a SITL log recorded at speedup S
still gives slots of tau vehicle seconds. Each vehicle's clock is mapped to log time by a
least-squares line over its position samples; the grid is vehicle 1's clock, starting at
the first velocity set-point sent to any vehicle (or its first position sample) and ending
where the first vehicle's samples end. A vehicle's NED position is placed in the
scenario's plane as the hangar plus (east, north): its home is the hangar.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.model import channel
from mavtwin.model.motion import HEADING_XY
from mavtwin.model.plane import ned_to_plane, observe
from mavtwin.model.scenario import Scenario
from mavtwin.tlog.flight import Flight


@dataclass
class SlotGrid:
    t_s: np.ndarray
    """(S+1,) slot boundaries, vehicle 1's clock, s."""
    xy: np.ndarray
    """(S+1, V, 2) positions at the boundaries in the scenario plane, m."""
    alt_m: np.ndarray
    """(S+1, V) heights above home."""
    sum_rate: np.ndarray
    """(S,) noiseless sum rate at each slot's end, bit/s/Hz."""
    reported: int = 0
    """Vehicle-slots whose rates are the vehicle's own report (the rest: the twin's model)."""


def _clock_fit(pos: list) -> tuple[float, float]:
    """log_t = a + b * boot_s for one vehicle."""
    p = np.array([(r[1] / 1000.0, r[0]) for r in pos])
    if len(p) < 2 or np.ptp(p[:, 0]) == 0:
        return (p[0, 1] - p[0, 0], 1.0) if len(p) else (0.0, 1.0)
    b, a = np.polyfit(p[:, 0], p[:, 1], 1)
    return float(a), float(b)


def _nearest(times: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Index of the nearest of the sorted ``times`` to each of ``q``."""
    if len(times) == 1:
        return np.zeros(len(q), dtype=np.intp)
    i = np.searchsorted(times, q).clip(1, len(times) - 1)
    return i - (q - times[i - 1] < times[i] - q)


def grid(fl: Flight, sc: Scenario) -> SlotGrid | None:
    """None when no vehicle has position samples."""
    vs = [v for v in fl.vehicles.values() if len(v.pos) >= 2]
    if not vs:
        return None
    fits = [_clock_fit(v.pos) for v in vs]
    a1, b1 = fits[0]
    to_ref = lambda t: (t - a1) / b1  # log time -> vehicle 1's boot seconds
    sps = [sp[0] for v in vs for sp in v.setpoints]
    start = to_ref(min(sps)) if sps else vs[0].pos[0][1] / 1000.0
    ends = [to_ref(a + b * v.pos[-1][1] / 1000.0) for v, (a, b) in zip(vs, fits)]
    tau = sc.episode.tau_s
    n = int(np.floor((min(ends) - start) / tau + 1e-9))
    t = start + tau * np.arange(max(n, 0) + 1)
    hangar = sc.hangar
    xy = np.zeros((len(t), len(vs), 2))
    alt = np.zeros((len(t), len(vs)))
    boots = []
    for j, (v, (a, b)) in enumerate(zip(vs, fits)):
        boot = ((a1 + b1 * t) - a) / b * 1000.0  # each boundary on vehicle j's own clock, ms
        boots.append(boot)
        p = np.array([r[1:] for r in v.pos], dtype=float)
        n_, e_, d_ = (np.interp(boot, p[:, 0], p[:, k]) for k in (1, 2, 3))
        xy[:, j] = ned_to_plane(np.stack([n_, e_], axis=-1), hangar)
        alt[:, j] = -d_
    users = sc.user_xy()
    if sc.twin.physical_rates != "reported":
        rates = channel.sum_rate_noiseless(xy[1:], users, sc.uavs.height_m, sc.channel).reshape(-1)
        return SlotGrid(t, xy, alt, rates)
    # the vehicles measured the world: each slot's end takes each vehicle's report nearest it (within tau / 2)
    r = channel.rates(xy[1:], users, sc.uavs.height_m, sc.channel)  # (S, N, V): the model where no report
    reported = 0
    for j, (v, boot) in enumerate(zip(vs, boots)):
        times, rep = v.whole_reports()
        if not len(times) or rep.shape[1] != len(users):
            continue
        i = _nearest(times, boot[1:])
        near = np.abs(times[i] - boot[1:]) <= 500.0 * tau
        r[near, :, j] = rep[i[near]]
        reported += int(near.sum())
    return SlotGrid(t, xy, alt, channel.sum_rate(r).reshape(-1), reported)


def transitions(g: SlotGrid, sc: Scenario, still_m: float = 0.5, wall_m: float = 2.0) -> dict[str, np.ndarray]:
    """DQN transitions from the grid: obs, heads (N, E, S, W = 0..3), raw reward (the slot's
    noiseless sum rate), next obs.

    A UAV's heading is the one nearest its move over the slot. One that moved less than
    ``still_m`` took a heading into the wall it is at (within ``wall_m``): the ideal rule
    clips that move to nothing, so any such heading gives this very transition. A still
    UAV away from every wall was hovering, which the agent cannot do: that slot is left out.
    """
    if g.xy.shape[1] != sc.uavs.count:
        raise ConfigError(f"the log has {g.xy.shape[1]} vehicle(s) with positions; scenario {sc.name!r} has "
                         f"{sc.uavs.count} UAVs: transitions need one vehicle per UAV")
    d = g.xy[1:] - g.xy[:-1]  # (S, V, 2)
    heads = np.argmax(d @ HEADING_XY.T, axis=-1)
    still = np.linalg.norm(d, axis=-1) < still_m
    x, y = g.xy[:-1, :, 0], g.xy[:-1, :, 1]
    walls = np.stack([y >= sc.area.height_m - wall_m, x >= sc.area.width_m - wall_m, y <= wall_m, x <= wall_m], -1)
    heads = np.where(still, np.argmax(walls, axis=-1), heads)
    keep = ~(still & ~walls.any(-1)).any(axis=1)
    obs, nxt = g.xy[:-1][keep], g.xy[1:][keep]
    return {"obs": observe(obs, sc), "heads": heads[keep].astype(np.int64),
            "reward": g.sum_rate[keep].astype(np.float32), "next_obs": observe(nxt, sc)}


def save_transitions(tr: dict[str, np.ndarray], path: str | Path, sc: Scenario) -> Path:
    """An .npz of the transitions, with the scenario they were computed for."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        np.savez(f, scenario=np.array(sc.name), **tr)
    return path


def load_transitions(path: str | Path, sc: Scenario) -> dict[str, np.ndarray]:
    """Read and check a transitions file for scenario ``sc``; errors name what is wrong."""
    try:
        with np.load(path, allow_pickle=False) as z:
            tr = {k: z[k] for k in ("obs", "heads", "reward", "next_obs")}
            name = str(z["scenario"]) if "scenario" in z else None
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"{path} is not a mavtwin transitions file (from 'mavtwin replay --to-transitions'): {exc}") from None
    m, n = sc.uavs.count, len(tr["obs"])
    shapes = {"obs": (n, 2 * m), "heads": (n, m), "reward": (n,), "next_obs": (n, 2 * m)}
    for k, want in shapes.items():
        if tr[k].shape != want:
            raise ConfigError(f"{path}: {k} has shape {tr[k].shape}, scenario {sc.name!r} wants {want}")
    if name is not None and name != sc.name:
        raise ConfigError(f"{path} was made for scenario {name!r}, not {sc.name!r}")
    if n and not (((tr["heads"] >= 0) & (tr["heads"] < 4)).all() and np.isfinite(tr["reward"]).all()):
        raise ConfigError(f"{path}: headings must be 0..3 and rewards finite")
    return tr
