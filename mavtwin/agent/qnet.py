"""Q-networks over a fleet's heading choices.

- ``joint``: one output per joint action (4^M), the paper's DQN (eq.7).
- ``factored``: action branching, a shared torso and one 4-way head per UAV, so the output
  grows as 4M rather than 4^M. Q of a joint action is the mean of its branches' values.
"""

from __future__ import annotations

import torch
from torch import nn

HEADINGS = 4


class QNet(nn.Module):
    def __init__(self, obs_dim: int, n_uavs: int, head: str = "factored", hidden: int = 256) -> None:
        super().__init__()
        if head not in ("joint", "factored"):
            raise ValueError(f"head must be 'joint' or 'factored', got {head!r}")
        self.head, self.m = head, n_uavs
        out = HEADINGS**n_uavs if head == "joint" else HEADINGS * n_uavs
        self.net = nn.Sequential(nn.Linear(obs_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, out))
        self.register_buffer("_pow", HEADINGS ** torch.arange(n_uavs))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, 4^M) for the joint head, (B, M, 4) for the factored one."""
        q = self.net(obs)
        return q if self.head == "joint" else q.view(-1, self.m, HEADINGS)

    def greedy(self, obs: torch.Tensor) -> torch.Tensor:
        """Greedy headings (B, M)."""
        q = self(obs)
        if self.head == "factored":
            return q.argmax(-1)
        a = q.argmax(-1, keepdim=True)
        return (a // self._pow) % HEADINGS

    def value(self, obs: torch.Tensor, headings: torch.Tensor) -> torch.Tensor:
        """Q(s, a) for headings (B, M) -> (B,)."""
        q = self(obs)
        if self.head == "factored":
            return q.gather(-1, headings.unsqueeze(-1)).squeeze(-1).mean(-1)
        return q.gather(-1, (headings * self._pow).sum(-1, keepdim=True)).squeeze(-1)

    def max_value(self, obs: torch.Tensor, online: QNet | None = None) -> torch.Tensor:
        """max_a Q(s, a) (B,); with ``online``, double DQN: online picks, self evaluates."""
        if online is None:
            q = self(obs)
            return q.max(-1).values.mean(-1) if self.head == "factored" else q.max(-1).values
        return self.value(obs, online.greedy(obs))
