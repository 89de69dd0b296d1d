"""Users who move: where each user is at every slot end of an episode (pure).

Random waypoint (``[users.mobility] model = "random-waypoint"``): each user starts the
episode where the layout puts it, walks at ``speed_mps`` toward a waypoint drawn uniformly
over the area, pauses there ``pause_s``, and draws the next. Time is counted in slots: a user
that reaches its waypoint mid-slot stands there until the slot ends, and a pause ends at the
first slot boundary past it. An episode's paths are drawn from (``seed``, the episode's
number), so every world at the same episode sees the same users, and each episode its own.
"""

from __future__ import annotations

import functools

import numpy as np

MODELS = ("static", "random-waypoint")
JUDGED_EPISODE = 1_000_000
"""The episode whose paths the physical space judges every policy on (the trained one, the
heuristic, the planners alike): a number no training run reaches, so a policy is never
judged on a crowd it trained on."""
KNOWN = ("every-slot", "episode-start")
"""What the twin knows of the users' positions: where they are at every slot, or only where
they stood when the episode started (its virtual UAVs then rate the users there, while the
physical UAVs, which measure, serve them where they are)."""


def paths(xy0: np.ndarray, speed_mps: float, pause_s: float, seed: int, episode: int, size_m: tuple[float, float],
          slots: int, tau_s: float) -> np.ndarray:
    """(slots + 1, N, 2): the users at the episode's start (``xy0``) and at each slot's end."""
    rng = np.random.default_rng([seed, episode])
    size = np.asarray(size_m, dtype=float)
    pos = np.array(xy0, dtype=float)
    n = len(pos)
    goal = rng.uniform((0.0, 0.0), size, size=(n, 2))
    wait = np.zeros(n)
    out = np.empty((slots + 1, n, 2))
    out[0] = pos
    step = speed_mps * tau_s
    for s in range(slots):
        walking = wait <= 0.0
        wait[~walking] -= tau_s
        d = goal - pos
        dist = np.hypot(d[:, 0], d[:, 1])
        arrive = walking & (dist <= step)
        go = walking & ~arrive
        pos[go] += d[go] * (step / dist[go])[:, None]
        pos[arrive] = goal[arrive]
        wait[arrive] = pause_s
        goal[arrive] = rng.uniform((0.0, 0.0), size, size=(int(arrive.sum()), 2))
        out[s + 1] = np.clip(pos, 0.0, size)
    return out


@functools.lru_cache(maxsize=8)
def _start(sc) -> np.ndarray:
    """The layout's users, drawn once (a hotspot layout is a Python loop): read-only, shared."""
    xy = sc.user_xy()
    xy.flags.writeable = False
    return xy


@functools.lru_cache(maxsize=8)
def _episode(sc, episode: int) -> np.ndarray:
    mob = sc.mobility
    path = paths(_start(sc), mob.speed_mps, mob.pause_s, mob.seed, episode, sc.size_m, sc.episode.slots, sc.episode.tau_s)
    path.flags.writeable = False  # shared by every caller of the cache
    return path


def users_at(sc, episode: int, slot_end: int) -> np.ndarray:
    """(N, 2) the scenario's users at the end of slot ``slot_end`` (0: the episode's start);
    read-only."""
    if sc.mobility.model == "static":
        return _start(sc)
    return _episode(sc, int(episode))[slot_end]
