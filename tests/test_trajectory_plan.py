"""The whole-episode trajectory planner: exact best paths, a fleet no single UAV can improve,
between the heuristic and the proven upper bound."""

import itertools

import numpy as np
import pytest

from mavtwin.model import channel, motion
from mavtwin.model.baselines import episode_return, heuristic_return
from mavtwin.model.episode_bound import episode_bound
from mavtwin.model.scenario import load
from mavtwin.model.trajectory_plan import Trajectory, best_path, lattice, plan


def _tiny(m: int, slots: int = 6):
    return load("paper").replace(area__width_m=40.0, area__height_m=32.0, uavs__count=m, users__count=9, users__seed=5,
                                 episode__slots=slots)


def _cells_of(sc, heads):
    """The cells a heading sequence (T, M) visits from the hangar, by the env's move rule."""
    _, _, index = lattice(sc)
    xy = np.tile(sc.hangar, (heads.shape[1], 1))
    out = []
    for h in heads:
        xy = motion.move(xy, h, sc.step_m, sc.size_m)
        out.append([index[tuple(p)] for p in xy])
    return np.array(out)


def test_the_lattice_moves_as_the_env_moves():
    sc = _tiny(1)
    cells, nxt, index = lattice(sc)
    assert len(index) == len(cells) == len(np.unique(cells, axis=0))
    for c in range(len(cells)):
        for h in range(4):
            assert np.array_equal(cells[nxt[c, h]], motion.move(cells[c], np.array(h), sc.step_m, sc.size_m))


def test_best_path_is_the_best_of_every_heading_sequence():
    sc = _tiny(1, slots=5)
    cells, nxt, index = lattice(sc)
    start = index[(0.0, 0.0)]
    gain = np.random.default_rng(2).random((5, len(cells)))
    path, total = best_path(gain, nxt, start)
    best = -np.inf
    for seq in itertools.product(range(4), repeat=5):
        c, s = start, 0.0
        for t, h in enumerate(seq):
            c = nxt[c, h]
            s += gain[t, c]
        best = max(best, s)
    assert total == pytest.approx(best, rel=1e-12)
    assert total == pytest.approx(gain[np.arange(5), path].sum(), rel=1e-12)
    assert all(path[t + 1] in nxt[path[t]] for t in range(4)) and path[0] in nxt[start]  # one move a slot


def test_one_uav_gets_the_episode_optimum():
    """With M = 1 the best response is the optimum: the best of all 4^T flights."""
    sc = _tiny(1, slots=5)
    users, best = sc.user_xy(), -np.inf
    for seq in itertools.product(range(4), repeat=sc.episode.slots):
        xy, s = sc.hangar[None], 0.0
        for h in seq:
            xy = motion.move(xy, np.array([h]), sc.step_m, sc.size_m)
            s += float(channel.sum_rate_noiseless(xy, users, sc.uavs.height_m, sc.channel))
        best = max(best, s)
    assert episode_return(sc, Trajectory(sc)) == pytest.approx(best, rel=1e-12)


@pytest.mark.parametrize("m", [4, 8])
def test_no_single_uav_can_improve_the_plan(m):
    sc = load("paper").replace(uavs__count=m, users__count=40, episode__slots=20)
    heads = plan(sc)
    got = episode_return(sc, Trajectory(sc))
    assert heuristic_return(sc) < got < episode_bound(sc).upper
    cells, nxt, index = lattice(sc)
    paths = _cells_of(sc, heads)
    r = channel.rate_from_dist_sq(channel.distance_sq(cells, sc.user_xy(), sc.uavs.height_m), sc.channel).T
    assert float(r[paths].max(1).sum()) == pytest.approx(got, rel=1e-9)  # the headings fly the planned cells
    for j in range(sc.uavs.count):
        others = np.delete(r[paths], j, axis=1).max(1)
        _, alone_best = best_path(np.maximum(others[:, None, :], r[None]).sum(-1), nxt, index[(0.0, 0.0)])
        assert alone_best <= got * (1 + 1e-9), j
