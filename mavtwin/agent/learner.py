"""The DQN learner: online and target networks, optimiser, replay, n-step window and RNGs.

``act`` explores epsilon-greedily per UAV heading (or on the joint action), ``record`` turns
a slot of the batched worlds into replay transitions, ``learn`` takes the gradient steps.
"""

from __future__ import annotations

import contextlib
import copy

import numpy as np
import torch

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.qnet import QNet, build
from mavtwin.agent.replay import NStep, Replay
from mavtwin.agent.seeds import run_seeds
from mavtwin.agent.td_step import LowPrecisionTarget, flush_denormals, taken_columns, td_grads
from mavtwin.model.baselines import FlyToPlacement, heading_toward
from mavtwin.model.scenario import Scenario


def _adam(qnet: QNet, lr: float) -> torch.optim.Adam:
    """Fused Adam (one kernel for all parameters: ~1.5x faster gradient steps on CPU here),
    where this torch has it for CPU; the plain one otherwise."""
    try:
        return torch.optim.Adam(qnet.parameters(), lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):
        return torch.optim.Adam(qnet.parameters(), lr=lr)


def _clip_grad_norm(params: list[torch.Tensor], max_norm: float) -> None:
    """``clip_grad_norm_``'s result, to the bit, without its pass multiplying every gradient
    by exactly 1.0 when the norm is under the cap (nearly every step here)."""
    utils = torch.nn.utils
    if not hasattr(utils, "get_total_norm"):  # torch < 2.6
        utils.clip_grad_norm_(params, max_norm)
        return
    total = utils.get_total_norm([p.grad for p in params])
    if not bool(max_norm / (total + 1e-6) >= 1.0):  # torch's own coefficient; NaN clips as torch does
        utils.clip_grads_with_norm_(params, max_norm, total)


class Agent:
    def __init__(self, cfg: DQNConfig, sc: Scenario) -> None:
        self.cfg = cfg
        seeds = run_seeds(cfg.seed)
        torch.manual_seed(seeds.network)  # the network's initialisation below
        self.gen = torch.Generator().manual_seed(seeds.replay)
        self.rng = np.random.default_rng(seeds.exploration)
        self.qnet = build(cfg, sc)
        obs_dim, n_uavs = self.qnet.net[0].in_features, sc.uavs.count  # the replay keeps the network's inputs
        self.target = copy.deepcopy(self.qnet)
        self.opt = _adam(self.qnet, cfg.lr)
        self.params = list(self.qnet.parameters())
        self.low = LowPrecisionTarget(self.target, torch.bfloat16) if cfg.precision == "bf16" else None
        self.marginal = cfg.credit == "marginal"
        self.replay = Replay(cfg.buffer_size, obs_dim, n_uavs, returns=n_uavs if self.marginal else 0)
        self.nstep = NStep(cfg.n_step, cfg.gamma)
        self.updates = 0
        # the heuristic, for guided exploration and the imitation loss: each UAV's slot of its
        # placement, and the area's size (observations are positions over it)
        self.expert = (FlyToPlacement(sc).targets, np.array(sc.size_m)) if cfg.guide or cfg.imitate else None

    def expert_headings(self, inputs: torch.Tensor) -> np.ndarray:
        """The heuristic's headings (B, M) at network inputs or observations: both begin with
        the M normalised positions."""
        targets, size = self.expert
        m = len(targets)
        return heading_toward(np.asarray(inputs[:, :2 * m]).reshape(-1, m, 2) * size, targets)

    def act(self, obs: torch.Tensor, eps: float) -> np.ndarray:
        """Headings (E, M): greedy, each replaced by an exploratory one with probability eps:
        the heuristic's with probability ``guide``, else a random one."""
        with torch.no_grad():
            heads = self.qnet.greedy(obs).numpy()
        explore = self.rng.random(heads.shape if self.cfg.eps_per_uav else (len(heads), 1)) < eps
        other = self.rng.integers(0, 4, heads.shape)
        if self.cfg.guide:
            other = np.where(self.rng.random(heads.shape) < self.cfg.guide, self.expert_headings(obs), other)
        return np.where(explore, other, heads)

    def record(self, obs, heads, reward_scaled, final_obs, truncated) -> None:
        """One slot of every world; complete n-step transitions go to the replay buffer. The
        reward is (E,), or (E, M) with credit 'marginal'."""
        x, x_final = self.qnet.inputs(torch.as_tensor(obs)), self.qnet.inputs(torch.as_tensor(final_obs))
        for tr in self.nstep.push(x, torch.as_tensor(heads), torch.as_tensor(reward_scaled, dtype=torch.float32),
                                  x_final, torch.as_tensor(truncated)):
            self.replay.add(*tr)

    def drop_window(self) -> None:
        """The worlds' episodes were cut short: their unfinished n-step returns are dropped."""
        self.nstep.window = []

    def learn(self, imitate: float | None = None) -> list[float]:
        """grad_steps TD updates once the buffer holds learning_starts; their TD losses.
        ``imitate``: the imitation loss's weight now (``DQNConfig.imitation``; default the
        config's ``imitate``)."""
        imitate = self.cfg.imitate if imitate is None else imitate
        cfg, losses = self.cfg, []
        if self.replay.size < cfg.learning_starts:
            return losses
        if self.low is not None:
            with flush_denormals():
                return [self._low_precision_step(*self.replay.sample(cfg.batch_size, self.gen)) for _ in range(cfg.grad_steps)]
        for _ in range(cfg.grad_steps):
            o, h, ret, o2, disc = self.replay.sample(cfg.batch_size, self.gen)
            online = self.qnet if cfg.double else None
            with torch.no_grad():  # TD target: n-step return + discounted bootstrap
                if self.marginal:  # each branch bootstraps on its own gains
                    y = ret + disc[:, None] * self.target.branch_max(o2, online)
                else:
                    y = ret + disc * self.target.max_value(o2, online)
            out = self.qnet(o)
            loss = torch.nn.functional.smooth_l1_loss(self.qnet.values_at(out, h, per_branch=self.marginal), y)
            losses.append(loss.item())
            if imitate:  # after the TD loss is logged: the curves stay comparable across runs
                loss = loss + imitate * self.qnet.margin_loss(out, torch.as_tensor(self.expert_headings(o)), cfg.imitate_margin)
            self.opt.zero_grad()
            loss.backward()
            self._step_and_sync()
        return losses

    def _low_precision_step(self, o, h, ret, o2, disc) -> float:
        """The same TD update in bfloat16 products (``td_step``): targets from the target
        network's low-precision copy (fp32 out), the gradient derived by hand."""
        online = self.qnet if self.cfg.double else None
        # double DQN: the online net picks the next action, its products autocast to bfloat16 too
        pick = torch.autocast("cpu", dtype=torch.bfloat16) if online is not None else contextlib.nullcontext()
        with torch.no_grad(), pick:
            if self.marginal:
                y = ret + disc[:, None] * self.low.net.branch_max(o2, online)
            else:
                y = ret + disc * self.low.net.max_value(o2, online)
        loss = td_grads(self.qnet, o, taken_columns(self.qnet, h), y,
                        mean_branches=self.qnet.head == "factored" and not self.marginal)
        self._step_and_sync()
        return loss

    def _step_and_sync(self) -> None:
        """Clip the gradient, take the Adam step, and copy the target network when due."""
        _clip_grad_norm(self.params, self.cfg.max_grad_norm)
        self.opt.step()
        self.updates += 1
        if self.updates % self.cfg.target_every == 0:
            self.target.load_state_dict(self.qnet.state_dict())
            if self.low is not None:
                self.low.sync(self.target)

    def state(self) -> dict:
        return {"qnet": self.qnet.state_dict(), "target": self.target.state_dict(), "opt": self.opt.state_dict(),
                "replay": self.replay.state_dict(), "nstep": self.nstep.window, "rng": self.rng.bit_generator.state,
                "gen": self.gen.get_state(), "updates": self.updates}

    def load_state(self, st: dict) -> None:
        self.qnet.load_state_dict(st["qnet"])
        self.target.load_state_dict(st["target"])
        if self.low is not None:
            self.low.sync(self.target)
        self.opt.load_state_dict(st["opt"])
        self.replay.load_state_dict(st["replay"])
        self.nstep.window = st["nstep"]
        self.rng.bit_generator.state = st["rng"]
        self.gen.set_state(st["gen"])
        self.updates = st["updates"]
