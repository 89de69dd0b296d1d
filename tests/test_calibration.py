"""The twin on what its physical UAVs measured: the rewards, the calibration of its channel,
and the physical space judged in the true world."""

from pathlib import Path

import numpy as np
import pytest
from conftest import write_world

from mavtwin.envs.worlds import MixedWorlds
from mavtwin.model.calibration import ChannelFit, distance_db, snr_db
from mavtwin.model.scenario import load

ROOT = Path(__file__).resolve().parents[1]


def test_calibration_finds_the_worlds_exponent_and_g0_from_a_wrong_start(tmp_path):
    f = write_world(tmp_path, "theta = 2.7\ng0_db = -37.0")
    sc = load(f)
    assert sc.channel.theta == 2.0  # the twin starts from the paper's model
    env = MixedWorlds(sc, 16, physical=2)
    env.reset(np.arange(16))
    rng = np.random.default_rng(0)
    rows = []
    for t in range(2 * sc.episode.slots):
        env.step(rng.integers(0, 4, (16, 4)))
        if (t + 1) % sc.episode.slots == 0:
            rows.append(env.episode_end())
    ch = env.core.model.ch
    assert abs(ch.theta - 2.7) < 1e-6 and abs(ch.g0_db + 37.0) < 1e-4
    assert rows[0]["twin_residual_mean"] < -1.0 and rows[0]["twin_residual_var"] > 0.1  # the model before the fit
    assert abs(rows[1]["twin_residual_mean"]) < 1e-6 and rows[1]["twin_residual_var"] < 1e-9  # and after


def test_the_fit_is_robust_to_blocked_links():
    rng = np.random.default_rng(1)
    x = rng.uniform(7, 24, 50_000)
    y = 94.0 - 2.3 * x + rng.normal(0, 2.0, x.size)
    y[rng.random(x.size) < 0.15] -= 25.0  # a blocker on 15 % of the links, at random
    fit = ChannelFit()
    fit.add(x, y)
    assert abs(fit.line()[1] - 2.3) < 0.02
    assert abs(np.polyfit(x, y, 1)[0] + 2.3) < 0.02  # (uncorrelated with distance: least squares agrees)
    np.testing.assert_allclose(snr_db(np.log2(1 + 10 ** (y[:3] / 10))), y[:3])
    assert distance_db(np.array([100.0]), 1.0)[0] == pytest.approx(10.0)


def test_the_physical_space_is_the_true_world():
    sc = load("paper-shadowed")
    from mavtwin.agent.dqn import DQNConfig, train

    r = train(DQNConfig(scenario="paper-shadowed", physical=2, steps=800, n_envs=16, mavlink_worlds=0,
                                learning_starts=256, batch_size=64, select_every=0))
    from mavtwin.oracle.truth import world_placement

    assert r.bound_return == world_placement(sc).sum_rate * sc.episode.slots
    assert r.history[-1]["twin_residual_var"] > 0


@pytest.mark.parametrize("noise_model, marginal", [("per_pair", False), ("per_pair", True), ("reward", False)])
def test_measured_rewards_are_the_paper_rewards_when_the_measurements_are_the_model(noise_model, marginal):
    """The reported path's association, noise draws and marginal gains are the paper path's:
    fed the model's own rates for the physical UAVs, it gives the same rewards."""
    from mavtwin.model import noise
    from mavtwin.model.calibration import TwinChannel
    from mavtwin.model.rewards import measured_rewards, slot_rewards

    sc = load("paper")
    users, h = sc.user_xy(), sc.uavs.height_m
    xy = np.random.default_rng(2).uniform(0, 200, (16, 4, 2))
    keys = np.array([noise.stream_key(s) for s in range(16)], dtype=np.uint64)
    counters = np.arange(16, dtype=np.uint64) * 7
    for k in (0, 1, 3, 4):
        if marginal and noise_model != "per_pair":
            continue
        old = slot_rewards(xy, users, sc, np.arange(4) >= k, 0.8, noise_model, keys, counters, marginal)
        phys = TwinChannel(sc.channel).rates_by_uav(xy[:, :k], users, h)
        new = measured_rewards(xy, users, h, TwinChannel(sc.channel), phys, 0.8, noise_model, keys, counters, marginal)
        for a, b in ((old.train, new.train), (old.sum_rate, new.sum_rate), (old.per_uav, new.per_uav), (old.marginal, new.marginal)):
            if a is None:
                assert b is None
            else:
                np.testing.assert_allclose(b, a, rtol=1e-12)


def test_a_crashed_run_resumes_to_the_same_calibration_and_the_same_episodes(tmp_path):
    """The twin's fit (its sample, its residual map, its RNG) is in the checkpoint: a run cut
    off after an episode's checkpoint goes on exactly as one that was never stopped."""
    from mavtwin.agent.dqn import DQNConfig, train

    cfg = DQNConfig(scenario="paper-shadowed", physical=2, n_envs=16, mavlink_worlds=0, steps=2400, checkpoint_every=800,
                    select_every=0, learning_starts=256, batch_size=64)
    whole = train(cfg, run_dir=tmp_path / "whole")
    seen = []

    def crash(row):
        seen.append(row)
        if len(seen) == 2:  # after episode 1's checkpoint, before episode 2's
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train(cfg, run_dir=tmp_path / "cut", on_episode=crash)
    resumed = train(cfg, run_dir=tmp_path / "cut", resume=True)
    assert resumed.physical_return == whole.physical_return
    assert (tmp_path / "cut" / "episodes.csv").read_text() == (tmp_path / "whole" / "episodes.csv").read_text()
    assert "twin_theta" in (tmp_path / "whole" / "episodes.csv").read_text().splitlines()[0]


def _links(rng, moving: bool, slots: int = 200, worlds: int = 8, k: int = 4, n: int = 100):
    """Distances (dB) of ``worlds`` x ``k`` UAVs to ``n`` users over ``slots``: hovering within
    a metre of a placement each, or flying anywhere over the 500 m area; (slots, worlds, k, n)."""
    users = rng.uniform(0, 500, (n, 2))
    base = rng.uniform(100, 400, (worlds, k, 2))
    step = rng.uniform(-250, 250, (slots, worlds, k, 2)) if moving else rng.uniform(-1, 1, (slots, worlds, k, 2))
    xy = np.clip(base + step, 0, 500)
    d2 = ((xy[..., None, :] - users) ** 2).sum(-1) + 100.0 ** 2
    return distance_db(d2, 1.0), d2


def test_hovering_flights_cannot_tell_the_exponent_so_it_stays_the_models_and_g0_is_fitted():
    rng = np.random.default_rng(3)
    x, d2 = _links(rng, moving=False)
    link = np.arange(x[0].size).reshape(x[0].shape)
    # the world: exponent 2.15, and a building on every link longer than 350 m (-15 dB) that a
    # hovering UAV never flies out of: fixed per link, so to a line through them, distance
    y = 60.0 - 2.15 * x - 15.0 * (d2 > 350.0 ** 2) + rng.normal(0, 1.0, x.shape)
    before, after = ChannelFit(), ChannelFit()
    before.add(x, y)  # every pair one line, as the fit was: the buildings read as a steeper exponent
    after.add(x, y, link)
    a0, theta0 = before.line()
    a1, theta1 = after.line(prior_theta=2.0)
    assert theta0 - 2.15 > 0.2, theta0  # biased by the buildings (measured: 2.39)
    # the jitter's centimetres still say something (measured: a share of 0.53), not enough to decide it
    assert abs(theta1 - 2.0) < 0.1 and after.share < 0.9 and not after.identifiable, (theta1, after.share)
    # g0 alone carries the fit: right on the clear links (the buildings are the residual map's, by cell)
    clear = d2 <= 350.0 ** 2
    assert abs(np.mean((y - (a1 - theta1 * x))[clear])) < 0.5


def test_flights_over_the_area_decide_the_exponent_themselves():
    rng = np.random.default_rng(4)
    x, _ = _links(rng, moving=True)
    y = 60.0 - 2.6 * x + rng.normal(0, 4.0, x.shape)  # shadowing, independent per sample
    fit = ChannelFit()
    fit.add(x, y, np.arange(x[0].size).reshape(x[0].shape))
    _, theta = fit.line(prior_theta=2.0)
    assert abs(theta - 2.6) < 0.05 and fit.share > 0.99 and fit.identifiable, (theta, fit.share)


def test_a_uav_with_no_report_this_slot_feeds_the_calibration_nothing():
    from mavtwin.model import channel
    from mavtwin.model.calibration import TwinChannel
    from mavtwin.oracle.truth import truth_of
    from mavtwin.twin.calibrator import Calibrator

    sc = load("paper-shadowed")
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 1, (4, 2, 2)) * np.array(sc.size_m)
    r = truth_of(sc).rates_by_uav(xy)
    gaps = r.copy()
    gaps[1, 0] = gaps[3, 1] = np.nan  # between reports (a report period): NaN, nothing measured
    full, sparse = Calibrator(sc, worlds=4), Calibrator(sc, worlds=4)
    model = TwinChannel(sc.channel)
    keep = np.ones((4, 2), bool)
    keep[1, 0] = keep[3, 1] = False
    full.fit.add(distance_db(channel.distance_sq_by_uav(xy, sc.user_xy(), sc.uavs.height_m),
                             sc.channel.l0_m)[keep], snr_db(r)[keep], np.arange(r.size).reshape(r.shape)[keep])
    sparse.observe(model, xy, gaps)
    assert len(sparse.fit.x) == 6 * sc.users.count and np.isfinite(sparse.fit.x).all() and np.isfinite(sparse.fit.y).all()
    np.testing.assert_array_equal(sparse.fit.x, full.fit.x)
    np.testing.assert_array_equal(sparse.fit.u, full.fit.u)  # each pair keeps its link's id
    assert sparse.map.counts.sum() == 6 * sc.users.count
    none = Calibrator(sc, worlds=4)
    none.observe(model, xy, np.full_like(r, np.nan))  # a slot with no report at all
    assert len(none.fit.x) == 0 and np.isnan(none.episode_end(model)[1]["twin_residual_mean"])
