"""Whole-episode planning on the noiseless model: each UAV's best path, given the others'.

The greedy and beam planners look a few slots ahead. This one plans the whole episode at
once, open loop from the hangar, as iterated best response:
- **Every place a UAV can be** is one cell of a finite set: the positions the env's own move
  rule reaches from the hangar, clipping included. A move maps a cell to a cell.
- **One UAV's best path, the others fixed,** is exact dynamic programming over (slot, cell):
  slot t earns ``sum_n max(others_n(t), r(n, cell))``, the sum rate with that UAV there.
- **The fleet:** start from the fly-to-placement heuristic's paths, and give each UAV in turn
  its best path, until a round changes none. The return never falls (a path changes only
  when it earns more), so the plan earns at least the heuristic.

It is a local optimum (no two UAVs move together), so not the episode's optimum: the proven
upper bound (``episode_bound``) says how far that can be at most.
"""

from __future__ import annotations

import functools

import numpy as np

from mavtwin.model import channel, motion
from mavtwin.model.baselines import FlyToPlacement
from mavtwin.model.disk_cache import disk_cached
from mavtwin.model.scenario import Scenario

ROUNDS = 50
"""Best-response rounds at most; on the shipped layouts it stops after 3 or 4."""


def lattice(sc: Scenario) -> tuple[np.ndarray, np.ndarray, dict]:
    """Every reachable position (P, 2), the move table (P, 4) of cell indices, and each
    position's cell index by its (x, y)."""
    cells = sc.hangar[None]
    while True:  # closed under moves, so every cell's four moves have a cell (more than T slots reach)
        moved = motion.move(cells[:, None, :], np.arange(motion.HEADINGS)[None, :], sc.step_m, sc.size_m)
        grown = np.unique(np.concatenate([cells, moved.reshape(-1, 2)]), axis=0)
        if len(grown) == len(cells):
            break
        cells = grown
    index = {tuple(c): i for i, c in enumerate(cells)}  # exact floats: positions are sums of the same steps
    nxt = np.array([[index[tuple(p)] for p in row] for row in moved])
    return cells, nxt, index


def best_path(gain: np.ndarray, nxt: np.ndarray, start: int) -> tuple[np.ndarray, float]:
    """The cells (T,) after each of T moves from ``start`` that maximise the summed ``gain``
    (T, P), and that sum: backward induction, V_t(p) = gain_t(p) + max over moves V_{t+1}."""
    t_max, p = gain.shape
    value, pick = np.zeros(p), np.zeros((t_max, p), dtype=np.int64)  # pick[t, c]: the cell after c, at slot t + 1
    for t in range(t_max - 1, -1, -1):  # value starts as V_T = 0
        ahead = value[nxt]  # (P, 4)
        pick[t] = nxt[np.arange(p), ahead.argmax(1)]
        value = gain[t] + ahead.max(1)
    path = [nxt[start, value[nxt[start]].argmax()]]
    for t in range(1, t_max):
        path.append(pick[t - 1, path[-1]])
    path = np.array(path)
    return path, float(gain[np.arange(t_max), path].sum())


@functools.lru_cache(maxsize=16)
@disk_cached
def plan(sc: Scenario) -> np.ndarray:
    """The planned headings (T, M) on the twin's model: iterated best response from the
    heuristic's paths."""
    cells = lattice(sc)[0]
    return plan_on(sc, channel.rates(cells, sc.user_xy(), sc.uavs.height_m, sc.channel).T)


def plan_on(sc: Scenario, r: np.ndarray) -> np.ndarray:
    """``plan`` over any rate table ``r`` (P, N): each lattice cell's rate to each user, as a
    UAV there would have it (the twin's model, or an oracle's truth)."""
    cells, nxt, index = lattice(sc)
    start = index[tuple(sc.hangar)]
    t_max, m = sc.episode.slots, sc.uavs.count
    heuristic, xy, paths = FlyToPlacement(sc), np.repeat(cells[start][None], m, axis=0), np.zeros((t_max, m), dtype=np.int64)
    for t in range(t_max):
        xy = motion.move(xy, heuristic.headings(xy), sc.step_m, sc.size_m)
        paths[t] = [index[tuple(p)] for p in xy]

    score = float(r[paths].max(1).sum())
    for _ in range(ROUNDS):
        changed = False
        for j in range(m):
            others = np.delete(r[paths], j, axis=1).max(1) if m > 1 else np.zeros((t_max, r.shape[1]))  # (T, N)
            gain = np.maximum(others[:, None, :], r[None]).sum(-1)  # (T, P)
            path, value = best_path(gain, nxt, start)  # value: the fleet's return with UAV j on path
            if value > score * (1 + 1e-12):  # strictly more: the rounds end
                paths[:, j], score, changed = path, value, True
        if not changed:
            break
    prev = np.vstack([np.full((1, m), start), paths[:-1]])
    # the heading that moves each cell to the next (the first, where a wall makes two equal)
    heads = (nxt[prev] == paths[..., None]).argmax(-1)
    heads.setflags(write=False)  # cached: shared by every caller
    return heads


class Trajectory:
    """Open loop: flies ``plan(sc)``'s headings slot by slot, from the hangar."""

    name = "trajectory (best response)"

    def __init__(self, sc: Scenario, headings: np.ndarray | None = None) -> None:
        self.headings_by_slot = plan(sc) if headings is None else headings

    def headings(self, xy: np.ndarray, slots_left: int) -> np.ndarray:
        return self.headings_by_slot[len(self.headings_by_slot) - slots_left]
