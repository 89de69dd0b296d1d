"""precision='bf16': the hand-derived TD gradient against autograd's, and a run trained with it."""

import numpy as np
import pytest
import torch

from mavtwin.agent.dqn import DQNConfig, train
from mavtwin.agent.learner import Agent
from mavtwin.agent.qnet import QNet
from mavtwin.agent.td_step import _mlp_params, flush_denormals, taken_columns, td_grads
from mavtwin.model.baselines import random_return
from mavtwin.model.scenario import load

B, M = 256, 4
CASES = [("joint", "shared"), ("factored", "shared"), ("factored", "marginal")]


def _autograd(q: QNet, x, h, y, credit):
    """What Agent.learn's fp32 path differentiates: Huber of Q(s, a), or of each branch."""
    pred = q.branch_values(x, h) if credit == "marginal" else q.value(x, h)
    loss = torch.nn.functional.smooth_l1_loss(pred, y)
    return float(loss.detach()), torch.autograd.grad(loss, _mlp_params(q))


def _case(head, credit, seed=0):
    torch.manual_seed(seed)
    q = QNet(2 * M, M, head)
    x, h = torch.rand(B, 2 * M), torch.randint(0, 4, (B, M))
    # targets far enough off that both arms of the Huber loss are taken
    y = torch.randn((B, M) if credit == "marginal" else B) * 1.5
    return q, x, h, y


@pytest.mark.parametrize("head,credit", CASES)
def test_the_fp32_gradient_is_autograds(head, credit):
    q, x, h, y = _case(head, credit)
    loss, ref = _autograd(q, x, h, y, credit)
    got = td_grads(q, x, taken_columns(q, h), y, mean_branches=head == "factored" and credit == "shared", dtype=torch.float32)
    assert got == pytest.approx(loss, rel=1e-6)
    for p, r in zip(_mlp_params(q), ref):
        assert float((p.grad - r).norm() / r.norm()) < 1e-5


@pytest.mark.parametrize("head,credit", CASES)
def test_the_bf16_gradient_points_where_autograds_does(head, credit):
    q, x, h, y = _case(head, credit, seed=1)
    loss, ref = _autograd(q, x, h, y, credit)
    got = td_grads(q, x, taken_columns(q, h), y, mean_branches=head == "factored" and credit == "shared")
    assert got == pytest.approx(loss, rel=1e-2)
    for p, r in zip(_mlp_params(q), ref):
        # bfloat16 keeps 8 bits of mantissa: a few per cent off, never a different direction
        assert float((p.grad - r).norm() / r.norm()) < 0.1
        assert float(torch.nn.functional.cosine_similarity(p.grad.flatten(), r.flatten(), dim=0)) > 0.99


def test_denormals_flush_inside_the_block_only():
    tiny = torch.tensor([1e-39])  # a float32 denormal
    with flush_denormals():
        assert float(tiny * 1.0) == 0.0
    assert float(tiny * 1.0) > 0.0


def test_a_loaded_agent_rebuilds_its_bf16_target_copy():
    sc = load("paper")
    cfg = DQNConfig(precision="bf16", head="joint")
    a = Agent(cfg, sc)
    with torch.no_grad():
        for p in a.target.parameters():
            p.add_(torch.randn_like(p))  # a target unlike a fresh agent's
    b = Agent(cfg, sc)
    b.load_state(a.state())
    low = list(b.low.net.net.buffers())
    assert [t.dtype for t in low] == [torch.float32, torch.float32, torch.bfloat16, torch.bfloat16, torch.bfloat16, torch.float32]
    for lo, hi in zip(low, _mlp_params(a.target)):
        assert torch.equal(lo, hi.detach().to(lo.dtype))
    obs = torch.rand(16, 2 * M)
    with torch.no_grad():  # and the copy answers for the target, bfloat16's few digits apart
        low_q, q = b.low.net(obs), a.target(obs)
    assert low_q.dtype == torch.float32 and float((low_q - q).norm() / q.norm()) < 0.02


# slow (about 100 s): a whole 100k-transition run; the default run keeps the bf16 gradient
# checks above, which are where the kernel can be wrong
@pytest.mark.slow
def test_a_bf16_run_beats_random_by_the_fp32_margin():
    sc = load("paper")
    rand = random_return(sc)
    cfg = DQNConfig(steps=100_000, n_envs=128, seed=0, physical=2, delta=0.8, mavlink_worlds=0, precision="bf16")
    res = train(cfg)
    assert res.physical_return >= rand + 0.03 * res.bound_return, (res.share_of_bound, rand / res.bound_return)
    assert np.isfinite([h["train_return"] for h in res.history]).all()
    with pytest.raises(ValueError, match="precision"):
        DQNConfig(precision="fp16")
