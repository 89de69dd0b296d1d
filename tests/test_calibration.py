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
