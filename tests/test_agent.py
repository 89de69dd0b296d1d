"""The DQN's parts and a short training run that must beat a random policy clearly."""

import numpy as np
import pytest
import torch

from mavtwin.agent.dqn import DQNConfig, train
from mavtwin.agent.qnet import QNet
from mavtwin.agent.replay import NStep, Replay
from mavtwin.agent.rollout import physical_return
from mavtwin.envs.physical_space import PhysicalSpace
from mavtwin.model.baselines import random_return
from mavtwin.model.scenario import load


@pytest.mark.parametrize("head", ["joint", "factored"])
def test_qnet_greedy_is_the_argmax_of_value(head):
    torch.manual_seed(0)
    q = QNet(8, 4, head, hidden=32)
    obs = torch.rand(5, 8)
    g = q.greedy(obs)
    assert g.shape == (5, 4) and int(g.max()) < 4
    best = q.value(obs, g)
    assert torch.allclose(best, q.max_value(obs))
    for _ in range(20):
        other = torch.randint(0, 4, (5, 4))
        assert (q.value(obs, other) <= best + 1e-6).all()


def test_nstep_returns_and_truncation_bootstrap():
    ns = NStep(3, 0.5)
    obs = [torch.full((2, 1), float(t)) for t in range(5)]
    heads = torch.zeros(2, 4, dtype=torch.long)
    out = []
    for t in range(4):  # rewards 1, 2, 3, 4; the episode ends (truncates) after the 4th
        trunc = torch.tensor([t == 3, t == 3])
        out += ns.push(obs[t], heads, torch.full((2,), float(t + 1)), obs[t + 1], trunc)
    rets = sorted((float(o[0, 0]), float(r[0]), float(d[0]), float(n[0, 0])) for o, _, r, n, d in out)
    assert rets == [
        (0.0, 1 + 0.5 * 2 + 0.25 * 3, 0.125, 3.0),
        (1.0, 2 + 0.5 * 3 + 0.25 * 4, 0.125, 4.0),
        (2.0, 3 + 0.5 * 4, 0.25, 4.0),  # the tail bootstraps from the final observation
        (3.0, 4.0, 0.5, 4.0),
    ]
    assert ns.window == []


def test_replay_ring_wraps():
    r = Replay(5, 2, 4)
    for i in range(3):
        x = torch.full((2, 2), float(i))
        r.add(x, torch.zeros(2, 4, dtype=torch.long), torch.full((2,), float(i)), x, torch.ones(2))
    assert r.size == 5 and r.pos == 1
    assert sorted(r.ret.tolist()) == [0.0, 1.0, 1.0, 2.0, 2.0]


def test_presets_set_their_fields_and_overrides_win():
    q = DQNConfig.preset("quality", seed=4)
    assert (q.grad_steps, q.select_every, q.seed, q.head) == (4, 10_000, 4, "factored")
    assert DQNConfig.preset("quality", grad_steps=2).grad_steps == 2
    f = DQNConfig.preset("fleet", scenario="paper-m8")
    assert (f.grad_steps, f.select_every, f.credit, f.guide, f.eps_fraction, f.scenario) == (4, 10_000, "marginal", 0.5, 0.6, "paper-m8")
    # best-m4 is exactly the run measured as `--preset fleet --set eps_fraction=0.3 --set grad_steps=6`
    assert DQNConfig.preset("best-m4") == DQNConfig.preset("fleet", eps_fraction=0.3, grad_steps=6)
    # and fleet-imitate the runs measured as `--preset fleet --set imitate=0.0003 --set imitate_margin=0.001` at M = 16
    assert DQNConfig.preset("fleet-imitate") == DQNConfig.preset("fleet", imitate=0.0003, imitate_margin=0.001)
    with pytest.raises(ValueError, match="preset"):
        DQNConfig.preset("best")


def test_bad_config_names_the_field():
    with pytest.raises(ValueError, match="gamma"):
        DQNConfig(gamma=1.5)
    with pytest.raises(ValueError, match="head"):
        DQNConfig(head="wide")
    with pytest.raises(ValueError, match="physical"):
        train(DQNConfig(physical=9, steps=100))


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])  # the second seed: 7 s more
def test_short_training_beats_random_by_a_margin(seed):
    sc = load("paper")
    rand = random_return(sc)  # about 83 % of the bound
    res = train(DQNConfig(steps=100_000, n_envs=128, seed=seed, physical=2, delta=0.8, mavlink_worlds=0))
    assert res.physical_return >= rand + 0.03 * res.bound_return, (seed, res.share_of_bound, rand / res.bound_return)
    assert res.history and res.history[-1]["step"] <= 100_000 + 128
    assert physical_return(res.qnet, PhysicalSpace(sc)) == res.physical_return  # greedy and noiseless: repeatable


def test_same_seed_same_result():
    a = train(DQNConfig(steps=8_000, n_envs=32, seed=3, learning_starts=1_000))
    b = train(DQNConfig(steps=8_000, n_envs=32, seed=3, learning_starts=1_000))
    assert a.physical_return == b.physical_return
    assert [h["train_return"] for h in a.history] == [h["train_return"] for h in b.history]


def test_rate_state_says_what_each_uav_serves():
    from mavtwin.agent.state import RateState
    from mavtwin.model import channel
    from mavtwin.model.baselines import best_placement

    sc = load("paper")
    bound = best_placement(sc).sum_rate
    st = RateState(sc, bound)
    xy = np.random.default_rng(0).uniform(0, 200, (3, 4, 2))
    obs = torch.as_tensor(xy / 200, dtype=torch.float32).reshape(3, 8)
    x = st(obs).numpy()
    assert x.shape == (3, 17) and np.allclose(x[:, :8], obs.numpy())
    assert np.allclose(x[:, 8:12].sum(-1), 1, atol=1e-5) and np.allclose(x[:, 12:16].sum(-1), 1, atol=1e-6)
    total = channel.sum_rate_noiseless(xy, sc.user_xy(), sc.uavs.height_m, sc.channel)
    assert np.allclose(x[:, 16], total / bound, rtol=1e-5) and (x[:, 16] <= 1 + 1e-6).all()


def test_a_rates_state_policy_trains_and_is_rebuilt_from_its_config(tmp_path):
    from mavtwin.evaluation.evaluate import load_policy

    cfg = DQNConfig(steps=4_000, n_envs=32, state="rates", learning_starts=1_000, select_every=0)
    res = train(cfg, run_dir=tmp_path / "r")
    import json

    saved = json.loads((tmp_path / "r" / "config.json").read_text())
    q = load_policy(tmp_path / "r", saved, load("paper"))
    obs = torch.rand(6, 8)
    assert q.net[0].in_features == 17 and torch.equal(q.greedy(obs), res.qnet.greedy(obs))
    with pytest.raises(ValueError, match="state"):
        DQNConfig(state="everything")


def test_training_runs_under_its_thread_count_and_gives_the_old_one_back():
    from mavtwin.agent.dqn import RunConfig

    before, seen = torch.get_num_threads(), []
    train(DQNConfig(steps=2_000, n_envs=20, learning_starts=500, select_every=0), RunConfig(threads=2),
          on_episode=lambda row: seen.append(torch.get_num_threads()))
    assert seen and set(seen) == {2} and torch.get_num_threads() == before
    with pytest.raises(ValueError, match="threads"):
        RunConfig(threads=0)


def test_plan_state_points_each_uav_at_its_slot_of_the_placement():
    from mavtwin.agent.qnet import build
    from mavtwin.model.baselines import FlyToPlacement

    sc = load("paper-m8")
    q = build(DQNConfig(scenario="paper-m8", state="plan"), sc)
    targets = FlyToPlacement(sc).targets
    obs = torch.as_tensor(targets / 200.0, dtype=torch.float32).reshape(1, 16)  # every UAV on its slot
    x = q.inputs(obs)
    assert x.shape == (1, 32) and q.net[0].in_features == 32
    assert torch.equal(x[:, :16], obs) and x[:, 16:].abs().max() < 1e-6
    hangar = torch.zeros(1, 16)  # from the hangar corner the offsets are the slots themselves
    assert torch.allclose(q.inputs(hangar)[:, 16:], obs)
