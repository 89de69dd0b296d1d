"""The rate model against hand-computed values, and the noise models' statistics."""

import math

import numpy as np
import pytest

from mavtwin.model import channel, noise
from mavtwin.model.rewards import slot_rewards
from mavtwin.model.scenario import load

SC = load("paper")
SNR = 1e-4 * 0.1 / (10 ** (-174 / 10 - 3) * 1e6)


def test_rate_by_hand():
    users = np.array([[3.0, 4.0], [100.0, 0.0]])
    uavs = np.array([[0.0, 0.0], [100.0, 10.0]])
    r = channel.rates(uavs, users, 5.0, SC.channel)
    # user 0 to UAV 0: L^2 = 9 + 16 + 25 = 50; user 1 to UAV 1: L^2 = 100 + 25 = 125
    assert r[0, 0] == pytest.approx(math.log2(1 + SNR / 50))
    assert r[1, 1] == pytest.approx(math.log2(1 + SNR / 125))
    assert r[1, 0] == pytest.approx(math.log2(1 + SNR / (100**2 + 25)))
    assert channel.sum_rate(r) == pytest.approx(math.log2(1 + SNR / 50) + math.log2(1 + SNR / 125))
    assert channel.sum_rate_noiseless(uavs, users, 5.0, SC.channel) == pytest.approx(channel.sum_rate(r))


def test_theta_and_reference_distance():
    ch = SC.replace(channel__theta=3.0, channel__l0_m=2.0).channel
    r = channel.rates(np.array([[0.0, 0.0]]), np.array([[0.0, 0.0]]), 4.0, ch)
    assert r[0, 0] == pytest.approx(math.log2(1 + ch.snr_at_l0 * (2.0 / 4.0) ** 3))


def test_scale_of_the_reference_scenario():
    users = SC.user_xy()
    start = np.zeros((4, 2))
    assert channel.sum_rate_noiseless(start, users, 5.0, SC.channel) == pytest.approx(1669.54, abs=0.01)


def test_per_uav_rates_partition_the_sum():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 200, (7, 4, 2))
    r = channel.rates(xy, SC.user_xy(), 5.0, SC.channel)
    assert np.allclose(channel.per_uav_rates(r).sum(-1), channel.sum_rate(r))


@pytest.mark.parametrize("lead", [(), (3,), (2, 5)])
def test_sum_by_uav_matches_a_mask_per_uav(lead):
    rng = np.random.default_rng(1)
    values, uav = rng.random((*lead, 50)), rng.integers(0, 5, (*lead, 50))
    uav[uav == 3] = 4  # UAV 3 serves nobody: its sum is exactly 0
    got = channel.sum_by_uav(values, uav, 6)
    assert got.shape == (*lead, 6)
    for j in range(6):
        assert np.allclose(got[..., j], (values * (uav == j)).sum(-1))
    assert (got[..., 3] == 0).all() and (got[..., 5] == 0).all()


def _pair_noise(delta, n_env=4000):
    keys = np.array([noise.stream_key(s) for s in range(n_env)], dtype=np.uint64)
    return delta**0.5 * noise.standard_normal(keys, np.zeros(n_env, dtype=np.uint64), 400)


@pytest.mark.parametrize("delta", [0.2, 0.8, 3.2])
def test_per_pair_noise_mean_zero_variance_delta(delta):
    z = _pair_noise(delta)
    assert abs(z.mean()) < 0.01 * delta**0.5 * 5
    assert z.var() == pytest.approx(delta, rel=0.01)


def test_noise_streams_deterministic_and_independent():
    k = np.array([noise.stream_key(7), noise.stream_key(8)], dtype=np.uint64)
    c = np.array([3, 3], dtype=np.uint64)
    a, b = noise.standard_normal(k, c, 1000), noise.standard_normal(k, c, 1000)
    assert (a == b).all()
    assert abs(np.corrcoef(a[0], a[1])[0, 1]) < 0.1
    # a batch row equals the same stream drawn alone
    alone = noise.standard_normal(k[1:], c[1:], 1000)
    assert (alone[0] == a[1]).all()


def test_noise_only_on_virtual_uavs_and_reward_model_variance():
    users = SC.user_xy()
    n = 3000
    xy = np.tile(np.array([[50.0, 50.0], [150.0, 50.0], [50.0, 150.0], [150.0, 150.0]]), (n, 1, 1))
    keys = np.array([noise.stream_key(s) for s in range(n)], dtype=np.uint64)
    ctr = np.zeros(n, dtype=np.uint64)
    all_phys = slot_rewards(xy, users, SC, np.zeros(4, bool), 0.8, "per_pair", keys, ctr)
    assert (all_phys.train == all_phys.sum_rate).all()
    rew = slot_rewards(xy, users, SC, np.array([False, True, True, True]), 0.8, "reward", keys, ctr)
    diff = rew.train - rew.sum_rate
    assert abs(diff.mean()) < 0.1 and diff.var() == pytest.approx(3 * 0.8, rel=0.08)
    pair = slot_rewards(xy, users, SC, np.ones(4, bool), 0.8, "per_pair", keys, ctr)
    bias = (pair.train - pair.sum_rate).mean()
    # a user takes the max of noisy rates: the twin sees virtual UAVs better than they are
    assert bias > 5.0


@pytest.mark.parametrize("m", [1, 4, 16])
def test_the_uav_major_distances_and_nearest_uav_are_the_user_major_ones_to_the_bit(m):
    rng = np.random.default_rng(m)
    users = rng.uniform(0, 200, (100, 2))
    xy = np.round(rng.uniform(0, 200, (7, m, 2)) / 50) * 50  # a coarse grid: many ties between UAVs
    xy[0] = xy[0, :1]  # a world whose UAVs all stand on one point
    l2 = channel.distance_sq(xy, users, 5.0)
    by_uav = channel.distance_sq_by_uav(xy, users, 5.0)
    assert by_uav.shape == (7, m, 100) and np.array_equal(by_uav, l2.swapaxes(-1, -2))
    best, dmin = channel.nearest_uav(by_uav)
    assert np.array_equal(best, l2.argmin(-1)) and np.array_equal(dmin, l2.min(-1))  # ties go to the lower index
    assert (best[0] == 0).all()
