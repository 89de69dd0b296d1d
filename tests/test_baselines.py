"""The static-placement bound and the fly-to-placement heuristic on the reference scenario."""

import numpy as np

from mavtwin.model import channel, motion
from mavtwin.model.baselines import FlyToPlacement, best_placement
from mavtwin.model.scenario import load

SC = load("paper")


def test_bound_beats_random_placements_and_heuristic_clears_90_percent():
    p = best_placement(SC, restarts=8, steps=200)
    users = SC.user_xy()
    rnd = np.random.default_rng(0).uniform(0, 200, (500, 4, 2))
    assert p.sum_rate > channel.sum_rate_noiseless(rnd, users, 5.0, SC.channel).max()
    assert 2100 < p.sum_rate < 2130  # the reference scale: about 2115 per slot
    pol = FlyToPlacement(SC, p)
    xy, total = np.zeros((4, 2)), 0.0
    for _ in range(SC.episode.slots):
        xy = motion.move(xy, pol.headings(xy), SC.step_m, (200.0, 200.0))
        s = channel.sum_rate_noiseless(xy, users, 5.0, SC.channel)
        assert s <= p.sum_rate + 1e-6
        total += s
    assert 0.92 < total / (SC.episode.slots * p.sum_rate) < 0.97  # the reference scale: about 94 %


def test_action_encoding_round_trip():
    a = np.arange(256)
    assert (motion.encode(motion.decode(a, 4)) == a).all()
    assert (motion.decode(np.array(1 + 2 * 4 + 3 * 64), 4) == [1, 2, 0, 3]).all()
    xy = motion.move(np.array([[0.0, 0.0], [199.0, 100.0]]), np.array([3, 1]), 8.0, (200.0, 200.0))
    assert (xy == [[0.0, 0.0], [200.0, 100.0]]).all()  # clipped to the area
