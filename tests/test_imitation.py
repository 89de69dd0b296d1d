"""The imitation loss (``imitate``): DQfD's large margin toward the heuristic's headings."""

import numpy as np
import pytest
import torch

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.learner import Agent
from mavtwin.agent.qnet import QNet
from mavtwin.errors import ConfigError
from mavtwin.model.baselines import FlyToPlacement, heading_toward
from mavtwin.model.scenario import load

SC = load("paper")


def test_margin_loss_by_hand_on_both_heads():
    q = torch.tensor([[[0.5, 0.2, 0.1, 0.0], [0.3, 0.31, 0.0, 0.0]]])  # one state, two UAVs' branches
    fac = QNet(4, 2, "factored", hidden=8)
    # UAV 0's expert (heading 0) leads by 0.3 > margin: 0; UAV 1's (heading 0) trails 0.31 + 0.05
    assert fac.margin_loss(q, torch.tensor([[0, 0]]), 0.05).item() == pytest.approx((0.0 + (0.36 - 0.3)) / 2)
    # expert heading 3 for UAV 0: 0.5 + 0.05 - 0; heading 1 for UAV 1: 0.3 + 0.05 - 0.31
    assert fac.margin_loss(q, torch.tensor([[3, 1]]), 0.05).item() == pytest.approx((0.55 + 0.04) / 2)
    assert fac.values_at(q, torch.tensor([[3, 1]]), per_branch=True).tolist() == [[0.0, pytest.approx(0.31)]]
    joint = QNet(4, 2, "joint", hidden=8)
    qj = (torch.arange(16.0) / 10)[None]  # Q of joint index j is j / 10
    # headings (1, 2) are index 1 + 4 * 2 = 9 (digit weights 1, 4); the best other is 15
    assert joint._pow.tolist() == [1, 4] and joint.values_at(qj, torch.tensor([[1, 2]])).item() == pytest.approx(0.9)
    assert joint.margin_loss(qj, torch.tensor([[1, 2]]), 0.05).item() == pytest.approx(1.5 + 0.05 - 0.9)
    assert joint.margin_loss(qj, torch.tensor([[3, 3]]), 0.05).item() == pytest.approx(0.0)


@pytest.mark.parametrize("credit", ["shared", "marginal"])
def test_imitation_alone_teaches_the_heuristic(credit):
    """TD targets of zero everywhere (gamma 0, no reward) leave only the margin to learn: the
    greedy policy must become the heuristic on states it never trained on."""
    cfg = DQNConfig(credit=credit, imitate=1.0, imitate_margin=0.1, gamma=0.0, steps=1, n_envs=8, batch_size=256,
                    learning_starts=256, buffer_size=4096, grad_steps=1, lr=3e-3, double=False, hidden=64)
    agent = Agent(cfg, SC)
    rng = np.random.default_rng(0)
    obs = torch.as_tensor(rng.random((4096, 8)), dtype=torch.float32)
    heads = torch.as_tensor(rng.integers(0, 4, (4096, 4)))
    ret = torch.zeros((4096, 4) if credit == "marginal" else 4096)
    agent.replay.add(obs, heads, ret, obs, torch.zeros(4096))
    before = torch.as_tensor(rng.random((2000, 8)), dtype=torch.float32)
    want = heading_toward(before.numpy().reshape(-1, 4, 2) * np.array(SC.size_m), FlyToPlacement(SC).targets)
    assert np.array_equal(agent.expert_headings(before), want)
    untrained = (agent.qnet.greedy(before).numpy() == want).mean()
    for _ in range(600):
        agent.learn()
    agree = (agent.qnet.greedy(before).numpy() == want).mean()
    assert untrained < 0.5 and agree > 0.95, (untrained, agree)


def test_without_imitation_the_loss_is_the_td_loss_alone():
    """imitate=0 changes nothing: the same seed gives the same weights with or without a margin set."""
    nets = []
    for margin in (0.02, 0.5):
        cfg = DQNConfig(imitate=0.0, imitate_margin=margin, steps=1, n_envs=8, batch_size=64, learning_starts=64,
                        buffer_size=256, grad_steps=5)
        agent = Agent(cfg, SC)
        rng = np.random.default_rng(3)
        obs = torch.as_tensor(rng.random((256, 8)), dtype=torch.float32)
        agent.replay.add(obs, torch.as_tensor(rng.integers(0, 4, (256, 4))), torch.rand(256, generator=torch.Generator().manual_seed(1)),
                         obs.roll(1, 0), torch.full((256,), 0.9))
        agent.learn()
        nets.append(torch.cat([p.detach().reshape(-1) for p in agent.qnet.parameters()]))
    assert torch.equal(nets[0], nets[1])


def test_bad_imitation_values_are_refused_by_name():
    for bad in ({"imitate": -1.0}, {"imitate": float("nan")}, {"imitate_margin": -0.1}, {"imitate_margin": float("inf")}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            DQNConfig(**bad)
    with pytest.raises(ConfigError, match="imitate needs precision 'fp32'"):
        DQNConfig(imitate=1.0, precision="bf16")


def test_the_weight_falls_to_zero_over_its_share_of_the_run():
    cfg = DQNConfig(imitate=0.5, imitate_decay=0.5, steps=1000)
    assert [cfg.imitation(s) for s in (0, 250, 500, 900)] == [0.5, 0.25, 0.0, 0.0]
    assert DQNConfig(imitate=0.5, steps=1000).imitation(900) == 0.5  # no decay: constant
