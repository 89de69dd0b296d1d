"""Q-networks over a fleet's heading choices.

- ``joint``: one output per joint action (4^M), the paper's DQN (eq.7).
- ``factored``: action branching, a shared torso and one 4-way head per UAV, so the output
  grows as 4M rather than 4^M. Q of a joint action is the mean of its branches' values.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mavtwin.errors import ConfigError
from mavtwin.model.motion import HEADINGS, joint_weights

JOINT_MAX_M = 8
"""The joint head's cap: 4^M outputs. At M = 9 that is 262,144 outputs of 256 weights each
(67M parameters in one layer); the factored head's 4M outputs have no such limit."""


def _argmax(q: torch.Tensor) -> torch.Tensor:
    """``q.argmax(-1)`` by numpy's: the same index (the first maximum; a NaN counts as one),
    13x faster for (128, 256) on CPU here. torch's ``amax`` is fast too; its ``max(-1)`` and
    ``argmax`` are not."""
    if q.device.type != "cpu":
        return q.argmax(-1)
    return torch.as_tensor(np.asarray(q.detach().float().numpy().argmax(-1)))


class QNet(nn.Module):
    def __init__(self, obs_dim: int, n_uavs: int, head: str = "factored", hidden: int = 256, state: nn.Module | None = None) -> None:
        """``obs_dim`` is the network's input: the observation's size, or what ``state`` (a
        fixed map of the observation, ``agent/state.py``) turns it into."""
        super().__init__()
        if head not in ("joint", "factored"):
            raise ConfigError(f"head must be 'joint' or 'factored', got {head!r}")
        if head == "joint" and n_uavs > JOINT_MAX_M:
            raise ConfigError(f"head 'joint' has 4^M outputs: M = {n_uavs} is past its cap of {JOINT_MAX_M} "
                              f"({HEADINGS ** n_uavs:,} outputs); use head 'factored' (4 outputs per UAV)")
        self.head, self.m = head, n_uavs
        out = HEADINGS**n_uavs if head == "joint" else HEADINGS * n_uavs
        self.net = nn.Sequential(nn.Linear(obs_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, out))
        # not a submodule: it holds no weights, so the policy file keeps only the net's
        object.__setattr__(self, "state", state)
        self.obs_dim = 2 * n_uavs  # the env's observation: every UAV's (x, y)
        # the joint integer's digit weights (unused by the factored head, whose M may pass 64 bits)
        self.register_buffer("_pow", torch.as_tensor(joint_weights(n_uavs)) if head == "joint" else torch.zeros(n_uavs, dtype=torch.long))

    def inputs(self, obs: torch.Tensor) -> torch.Tensor:
        """The network's input for an observation (B, 2M): the observation, or its ``state``
        map. An input already mapped (the replay buffer stores them so, computed once per
        transition rather than at every sample) passes as it is: 2M never equals 4M + 1."""
        return obs if self.state is None or obs.shape[-1] != self.obs_dim else self.state(obs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, 4^M) for the joint head, (B, M, 4) for the factored one."""
        q = self.net(self.inputs(obs))
        return q if self.head == "joint" else q.view(-1, self.m, HEADINGS)

    def greedy(self, obs: torch.Tensor) -> torch.Tensor:
        """Greedy headings (B, M)."""
        q = self(obs)
        if self.head == "factored":
            return _argmax(q)
        return (_argmax(q).unsqueeze(-1) // self._pow) % HEADINGS

    def value(self, obs: torch.Tensor, headings: torch.Tensor) -> torch.Tensor:
        """Q(s, a) for headings (B, M) -> (B,)."""
        return self.values_at(self(obs), headings)

    def _taken(self, headings: torch.Tensor) -> torch.Tensor:
        """The output index of headings (B, M): per branch (B, M, 1), or the joint one (B, 1)."""
        return headings.unsqueeze(-1) if self.head == "factored" else (headings * self._pow).sum(-1, keepdim=True)

    def values_at(self, q: torch.Tensor, headings: torch.Tensor, per_branch: bool = False) -> torch.Tensor:
        """From the network's output ``q``: Q(s, a) (B,), or with ``per_branch`` (factored
        head) each UAV's branch value of its heading (B, M)."""
        v = q.gather(-1, self._taken(headings)).squeeze(-1)
        return v if per_branch or self.head == "joint" else v.mean(-1)

    def margin_loss(self, q: torch.Tensor, expert: torch.Tensor, margin: float) -> torch.Tensor:
        """DQfD's large-margin loss, from the network's output ``q``, for expert headings
        (B, M): max_a [Q(s, a) + margin * (a != expert)] - Q(s, expert), per branch (factored)
        or on the joint action, then the mean. Zero where the expert's heading already leads
        every other by ``margin``."""
        taken = self._taken(expert)
        expert_q = q.gather(-1, taken)
        return ((q + margin).scatter(-1, taken, expert_q).amax(-1) - expert_q.squeeze(-1)).mean()

    def max_value(self, obs: torch.Tensor, online: QNet | None = None) -> torch.Tensor:
        """max_a Q(s, a) (B,); with ``online``, double DQN: online picks, self evaluates."""
        if self.head == "factored":
            return self.branch_max(obs, online).mean(-1)
        if online is None:
            return self(obs).amax(-1)
        return self.value(obs, online.greedy(obs))

    def branch_values(self, obs: torch.Tensor, headings: torch.Tensor) -> torch.Tensor:
        """Factored head: each UAV's branch value of its heading, (B, M)."""
        return self.values_at(self(obs), headings, per_branch=True)

    def branch_max(self, obs: torch.Tensor, online: QNet | None = None) -> torch.Tensor:
        """Factored head: each branch's best value (B, M); with ``online``, at online's pick."""
        return self(obs).amax(-1) if online is None else self.branch_values(obs, online.greedy(obs))


def build(cfg, sc) -> QNet:
    """The Q-network a config (DQNConfig, or its saved dict) trains, for scenario ``sc``."""
    from dataclasses import asdict

    from mavtwin.agent.state import PlanState, RateState, input_dim
    from mavtwin.model.baselines import FlyToPlacement, best_placement

    c = cfg if isinstance(cfg, dict) else asdict(cfg)
    state, m = c.get("state", "positions"), sc.uavs.count  # a run saved before 'state' saw positions
    extra = None
    if state == "rates":
        extra = RateState(sc, best_placement(sc).sum_rate)
    elif state == "plan":
        extra = PlanState(sc, FlyToPlacement(sc).targets)
    return QNet(input_dim(state, m), m, c["head"], c["hidden"], extra)
