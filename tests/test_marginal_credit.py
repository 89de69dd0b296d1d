"""Credit 'marginal': each UAV's head learns from what it adds to the sum rate, in the twin's view."""

import numpy as np
import pytest
import torch

from mavtwin.agent.dqn import DQNConfig, RunConfig, train
from mavtwin.agent.learner import Agent
from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.errors import ConfigError
from mavtwin.model import noise
from mavtwin.model.baselines import random_return
from mavtwin.model.rewards import marginal_gains, slot_rewards
from mavtwin.model.scenario import load

SC = load("paper")


def test_marginal_gain_is_the_sum_rate_less_the_fleet_without_that_uav():
    r = np.random.default_rng(0).normal(3.0, 2.0, (5, 40, 6))  # noisy rates may be negative
    g = marginal_gains(r)
    for j in range(6):
        without = np.delete(r, j, axis=-1).max(-1).sum(-1)
        assert np.allclose(g[:, j], r.max(-1).sum(-1) - without)
    assert (g >= 0).all() and (g.sum(-1) <= r.max(-1).sum(-1) + 1e-9).all()
    one = r[..., :1]
    assert np.array_equal(marginal_gains(one)[:, 0], one[..., 0].sum(-1))  # alone, a UAV earns it all


@pytest.mark.parametrize("virtual", [[False] * 4, [False, True, True, True], [True] * 4])
def test_asking_for_marginal_gains_leaves_the_rewards_as_they_were(virtual):
    users, n = SC.user_xy(), 64
    xy = np.random.default_rng(1).uniform(0, 200, (n, 4, 2))
    keys = np.array([noise.stream_key(s) for s in range(n)], dtype=np.uint64)
    ctr = np.arange(n, dtype=np.uint64)
    v = np.array(virtual)
    plain = slot_rewards(xy, users, SC, v, 0.8, "per_pair", keys, ctr)
    both = slot_rewards(xy, users, SC, v, 0.8, "per_pair", keys, ctr, marginal=True)
    assert plain.marginal is None and both.marginal.shape == (n, 4)
    assert np.array_equal(plain.train, both.train) and np.array_equal(plain.sum_rate, both.sum_rate)
    assert np.array_equal(plain.per_uav, both.per_uav)
    if not v.any():  # noiseless: each UAV's gain is at most what it delivers
        assert (both.marginal <= both.per_uav + 1e-9).all() and (both.marginal > 0).any()


def test_the_batched_core_reports_marginal_gains_only_when_asked():
    heads = np.ones((8, 4), dtype=np.int64)
    a, b = BatchedMixedFleet(SC, 8, physical=2), BatchedMixedFleet(SC, 8, physical=2, marginal=True)
    a.reset(5), b.reset(5)
    sa, sb = a.step(heads), b.step(heads)
    assert sa.marginal is None and sb.marginal.shape == (8, 4)
    assert np.array_equal(sa.reward, sb.reward)
    with pytest.raises(ConfigError, match="per_pair"):
        BatchedMixedFleet(SC, 8, physical=2, noise_model="reward", marginal=True)


def test_marginal_credit_refuses_what_it_cannot_learn_from(tmp_path):
    with pytest.raises(ValueError, match="credit"):
        DQNConfig(credit="marginal", head="joint")
    with pytest.raises(ValueError, match="credit"):
        DQNConfig(credit="marginal", noise_model="reward")
    with pytest.raises(ValueError, match="credit"):
        DQNConfig(credit="everyone")
    warm = tmp_path / "t.npz"
    warm.write_bytes(b"")  # refused before it is read
    with pytest.raises(ConfigError, match="warm_start.*marginal"):
        train(DQNConfig(credit="marginal", steps=256, n_envs=8, learning_starts=256), RunConfig(warm_start=str(warm)))


def test_each_branch_learns_toward_its_own_gain():
    """One state, every heading the same: each branch's value must go to its own reward (here
    in [0, 1) and different per UAV), which a shared sum cannot teach."""
    cfg = DQNConfig(credit="marginal", steps=1, n_envs=8, batch_size=64, learning_starts=64, buffer_size=64, grad_steps=1,
                    gamma=0.0, lr=3e-3, double=False, target_every=10**9)
    agent = Agent(cfg, SC)
    obs = torch.full((64, 8), 0.5)
    heads = torch.zeros(64, 4, dtype=torch.long)
    want = torch.tensor([0.1, 0.4, 0.2, 0.8])
    agent.replay.add(obs, heads, want.expand(64, 4), obs, torch.zeros(64))
    for _ in range(400):
        agent.learn()
    got = agent.qnet.branch_values(obs[:1], heads[:1])[0]
    assert torch.allclose(got, want, atol=0.02), got


# slow (about 15 s): a whole 100k-transition run; the default run keeps the per-branch
# learning check above
@pytest.mark.slow
def test_marginal_credit_trains_and_beats_random():
    res = train(DQNConfig(credit="marginal", steps=100_000, n_envs=128, seed=0, physical=2, delta=0.8, mavlink_worlds=0))
    rand = random_return(SC)
    assert res.physical_return >= rand + 0.03 * res.bound_return, (res.share_of_bound, rand / res.bound_return)


def test_guided_exploration_takes_the_heuristics_headings():
    from mavtwin.model.baselines import FlyToPlacement, heading_toward

    rng = np.random.default_rng(2)
    xy = rng.uniform(0, 200, (64, 4, 2))
    obs = torch.as_tensor(xy / 200.0, dtype=torch.float32).reshape(64, 8)
    want = heading_toward(xy.astype(np.float32), FlyToPlacement(SC).targets)
    greedy = Agent(DQNConfig(guide=1.0), SC).qnet.greedy(obs).numpy()
    guided = Agent(DQNConfig(guide=1.0), SC).act(obs, eps=1.0)
    assert np.array_equal(guided, want)  # every exploratory heading is the heuristic's
    assert np.array_equal(Agent(DQNConfig(guide=1.0), SC).act(obs, eps=0.0), greedy)
    half = np.stack([Agent(DQNConfig(guide=0.5, seed=s), SC).act(obs, eps=1.0) for s in range(8)])
    share = (half == want).mean()  # half the heuristic's, half uniform (a quarter of which agree)
    assert 0.5 + 0.125 - 0.05 < share < 0.5 + 0.125 + 0.05, share
    with pytest.raises(ValueError, match="guide"):
        DQNConfig(guide=1.5)


def test_a_checkpointed_marginal_replay_comes_back_per_uav(tmp_path):
    from mavtwin.agent.checkpoint import Checkpointer, load

    cfg = DQNConfig(credit="marginal", buffer_size=512, batch_size=64, learning_starts=64)
    a = Agent(cfg, SC)
    obs = torch.rand(100, 8)
    a.replay.add(obs, torch.randint(0, 4, (100, 4)), torch.rand(100, 4), obs, torch.full((100,), 0.9))
    Checkpointer(tmp_path, 1, 0).save({"agent": a.state()}, 100)
    b = Agent(cfg, SC)
    b.load_state(load(tmp_path)["agent"])
    assert b.replay.size == 100 and torch.equal(b.replay.ret[:100], a.replay.ret[:100]) and b.replay.ret.shape == (512, 4)
