"""The episode upper bound: proven (no rollout beats it, slot by slot), and tight where an
exact optimum can be computed."""

import itertools

import numpy as np

from mavtwin.model import channel, motion
from mavtwin.model.baselines import FlyToPlacement, best_placement, heuristic_return
from mavtwin.model.episode_bound import episode_bound, reach, slot_bound
from mavtwin.model.planners import Greedy
from mavtwin.model.scenario import load


def _tiny():
    """5 x 5 positions, 2 UAVs, 7 users, 6 slots: small enough to solve exactly."""
    sc = load("paper")
    return sc.replace(area__width_m=32.0, area__height_m=32.0, uavs__count=2, users__count=7, users__seed=3, episode__slots=6)


def test_reach_is_every_position_some_headings_lead_to():
    sc = _tiny()
    start = sc.hangar
    for t, pts in enumerate(reach(sc, 5), 1):
        brute = set()
        for seq in itertools.product(range(4), repeat=t):
            xy = start
            for h in seq:
                xy = motion.move(xy, np.array(h), sc.step_m, sc.size_m)
            brute.add(tuple(xy))
        assert set(map(tuple, pts)) == brute, t
    assert (0.0, 0.0) in set(map(tuple, reach(sc, 1)[0]))  # a move into the wall stays put


def test_the_bound_holds_against_the_exact_optimum_and_meets_it():
    """Dynamic programming over the joint positions gives the tiny scenario's true best
    episode; the bound is never below it, and here within 0.5 % of it."""
    sc = _tiny()
    users, h, ch, m, T = sc.user_xy(), sc.uavs.height_m, sc.channel, sc.uavs.count, sc.episode.slots
    joint = list(itertools.product(range(4), repeat=m))
    value = {tuple(np.tile(sc.uavs.hangar_xy_m, (m, 1)).ravel()): 0.0}
    per_slot_exact = []
    for _ in range(T):
        nxt = {}
        for key, v in value.items():
            xy = np.array(key).reshape(m, 2)
            for hs in joint:
                p = motion.move(xy, np.array(hs), sc.step_m, sc.size_m)
                r = float(channel.sum_rate_noiseless(p, users, h, ch))
                k = tuple(p.ravel())
                nxt[k] = max(nxt.get(k, -np.inf), v + r)
        value = nxt
        pts = [np.array(k).reshape(m, 2) for k in value]
        per_slot_exact.append(max(float(channel.sum_rate_noiseless(p, users, h, ch)) for p in pts))
    best = max(value.values())
    b = episode_bound(sc)
    assert b.upper >= best - 1e-9
    assert b.upper <= 1.005 * best  # measured: 1037.61 against 1036.81
    for ub, found, exact in zip(b.per_slot, b.per_slot_found, per_slot_exact):
        assert ub >= exact - 1e-9 and found <= exact + 1e-9  # proven above, found below


def test_a_lagrangian_bound_is_above_every_placement():
    rng = np.random.default_rng(5)
    r = rng.uniform(0, 3, (12, 9))
    upper, found = slot_bound(r, 3)
    exact = max(r[:, list(c)].max(1).sum() for c in itertools.combinations(range(9), 3))
    assert upper >= exact - 1e-9 >= found - 2e-9


def test_no_rollout_beats_the_bound_in_any_slot():
    """The heuristic, the greedy planner and random headings, slot by slot, on `paper`."""
    sc = load("paper")
    b = episode_bound(sc)
    users, h, ch = sc.user_xy(), sc.uavs.height_m, sc.channel
    rng = np.random.default_rng(0)
    policies = [FlyToPlacement(sc), Greedy(sc), None]
    for pol in policies:
        xy = sc.hangar_tiles(64 if pol is None else 1)
        for t in range(sc.episode.slots):
            hs = rng.integers(0, 4, xy.shape[:2]) if pol is None else pol.headings(xy[0], sc.episode.slots - t)[None]
            xy = motion.move(xy, hs, sc.step_m, sc.size_m)
            assert (channel.sum_rate_noiseless(xy, users, h, ch) <= b.per_slot[t] + 1e-9).all()
    bound = best_placement(sc).sum_rate * sc.episode.slots
    assert heuristic_return(sc) < b.upper < bound
    assert b.gap <= 1e-4 * b.upper  # every per-slot maximum met by a found placement, to 1e-4
