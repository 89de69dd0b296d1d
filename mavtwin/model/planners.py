"""Model-based planners on the twin's noiseless rate model: named baselines for the DQN.

Both know what the DQN must learn (the users, the rate model, the motion rule) and plan
over it exactly, with no noise, so they are the strongest baselines a learner here meets.

- ``Greedy``: each slot, the headings that maximise the next slot's sum rate.
- ``Beam``: receding horizon. A beam search ``horizon`` slots ahead keeps the ``beam`` best
  heading sequences by summed sum rate; the first headings of the best are flown, and it
  plans again next slot.

Which joint headings are tried: all 4^M while that is at most ``EXHAUSTIVE_MAX`` (M <= 4);
past that, a fleet's 4^M joint headings cannot be listed (4^16 = 4.3e9), so the greedy
step is coordinate ascent (each UAV in turn takes its best heading given the others', until
no UAV changes), and a beam node's children are that step and its 3M one-UAV changes.
"""

from __future__ import annotations

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.model import channel, motion
from mavtwin.model.scenario import Scenario

EXHAUSTIVE_MAX = 256
"""Joint headings listed in full up to this many (4^4)."""
SWEEPS = 8
"""Coordinate-ascent passes at most; it stops earlier when no UAV changes."""


class _Model:
    """The noiseless slot model, batched over candidate fleets: positions (..., M, 2)."""

    def __init__(self, sc: Scenario) -> None:
        self.sc, self.users, self.m = sc, sc.user_xy(), sc.uavs.count
        self.size = sc.size_m
        self.joint = motion.decode(np.arange(motion.HEADINGS**self.m), self.m) if motion.HEADINGS**self.m <= EXHAUSTIVE_MAX else None

    def move(self, xy: np.ndarray, heads: np.ndarray) -> np.ndarray:
        return motion.move(xy, heads, self.sc.step_m, self.size)

    def value(self, xy: np.ndarray) -> np.ndarray:
        return channel.sum_rate_noiseless(xy, self.users, self.sc.uavs.height_m, self.sc.channel)

    def ascent(self, xy: np.ndarray) -> np.ndarray:
        """Coordinate ascent on the next slot's sum rate, for each fleet of xy (B, M, 2) -> (B, M)."""
        b, m = xy.shape[:2]
        heads = np.zeros((b, m), dtype=np.int64)
        opts = self.move(xy[:, :, None, :], np.arange(motion.HEADINGS)[None, None, :])  # (B, M, 4, 2) each UAV's 4 moves
        # squared distance of every user to each option: (B, M, 4, N)
        d2 = ((opts[..., None, :] - self.users) ** 2).sum(-1) + self.sc.uavs.height_m**2
        rows = np.arange(b)
        for _ in range(SWEEPS):
            changed = False
            for j in range(m):
                cur = d2[rows[:, None], np.arange(m)[None, :], heads]  # (B, M, N) at the current headings
                others = np.delete(cur, j, axis=1).min(axis=1) if m > 1 else np.full(cur[:, 0].shape, np.inf)
                best_d2 = np.minimum(others[:, None, :], d2[:, j])  # (B, 4, N)
                score = channel.rate_from_dist_sq(best_d2, self.sc.channel).sum(-1)
                pick = score.argmax(-1)
                changed |= bool((pick != heads[:, j]).any())
                heads[:, j] = pick
            if not changed:
                break
        return heads

    def child_values(self, xy: np.ndarray, kids: np.ndarray) -> np.ndarray:
        """value(move(xy, kids)) for kids (B, C, M), from each UAV's 4 moves: every child's
        UAV stands at one of 4 known points, so the distances are found 4M times per fleet,
        not C*M times. The same floats as ``value``: each user's nearest UAV, then the rate."""
        opts = self.move(xy[:, :, None, :], np.arange(motion.HEADINGS)[None, None, :])  # (B, M, 4, 2)
        d2 = channel.distance_sq(opts, self.users, self.sc.uavs.height_m).swapaxes(-1, -2)  # (B, M, 4, N)
        near = None
        for j in range(self.m):
            dj = np.take_along_axis(d2[:, j], kids[:, :, j, None], axis=1)  # (B, C, N), C-ordered
            near = dj if near is None else np.minimum(near, dj)
        # summed along a contiguous axis, as value() sums: the same pairwise order, the same bits
        return channel.rate_from_dist_sq(near, self.sc.channel).sum(axis=-1)

    def children(self, xy: np.ndarray) -> np.ndarray:
        """Candidate joint headings per fleet: (B, C, M)."""
        if self.joint is not None:
            return np.broadcast_to(self.joint, (len(xy), *self.joint.shape))
        g = self.ascent(xy)
        m = self.m
        cand = np.repeat(g[:, None, :], 1 + 3 * m, axis=1)
        for j in range(m):
            for k in range(1, motion.HEADINGS):
                cand[:, 1 + 3 * j + (k - 1), j] = (g[:, j] + k) % motion.HEADINGS
        return cand


class Greedy:
    """One-step greedy: the headings with the best next-slot sum rate."""

    name = "greedy"

    def __init__(self, sc: Scenario) -> None:
        self.model = _Model(sc)

    def headings(self, xy: np.ndarray, slots_left: int = 1) -> np.ndarray:
        md = self.model
        if md.joint is None:
            return md.ascent(xy[None])[0]
        return md.joint[int(np.argmax(md.child_values(xy[None], md.joint[None])[0]))]


class Beam:
    """Receding-horizon beam search over the noiseless model."""

    def __init__(self, sc: Scenario, horizon: int = 3, beam: int = 16) -> None:
        if horizon < 1 or beam < 1:
            raise ConfigError(f"beam planner: horizon and beam must be >= 1, got horizon={horizon}, beam={beam}")
        self.model, self.horizon, self.beam = _Model(sc), horizon, beam
        self.name = f"beam (horizon {horizon}, beam {beam})"

    def headings(self, xy: np.ndarray, slots_left: int) -> np.ndarray:
        md = self.model
        nodes, score, first = xy[None], np.zeros(1), None
        for depth in range(max(1, min(self.horizon, slots_left))):
            kids = md.children(nodes)  # (B, C, M)
            total = (score[:, None] + md.child_values(nodes, kids)).ravel()
            keep = np.argsort(-total, kind="stable")[: self.beam]
            b, c = np.divmod(keep, kids.shape[1])
            first = kids[b, c] if depth == 0 else first[b]
            nodes, score = md.move(nodes[b], kids[b, c]), total[keep]
        return first[0]

