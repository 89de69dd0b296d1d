"""What the Q-network sees: the observation (normalised UAV positions), and, with state
'rates', what each UAV serves there, computed from the scenario's noiseless rate model, or,
with state 'plan', where each UAV's slot of the optimised static placement lies from it.

Why the network is given it: positions alone make it learn the users' layout from rewards;
each UAV's share of the sum rate and of the users, and the sum rate against the static bound,
say where a move can gain. They are a function of the positions the env already reports, so
the env, the .tlog transitions and the Gymnasium spaces are unchanged: only the network's
input grows, from 2M to 4M + 1 ('rates') or 4M ('plan').

Why 'plan': past M = 4 the hard part is who goes where, and the fly-to-placement heuristic
already knows a good answer. Given it, the DQN learns how to improve on it (the order of the
flight, serving users on the way) rather than the placement itself; the policy stays a
function of the positions alone.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mavtwin.agent.config import STATES
from mavtwin.errors import ConfigError
from mavtwin.model import channel
from mavtwin.model.scenario import Scenario


def input_dim(state: str, m: int) -> int:
    if state not in STATES:
        raise ConfigError(f"state must be one of {STATES}, got {state!r}")
    return {"positions": 2 * m, "rates": 4 * m + 1, "plan": 4 * m}[state]


class RateState(nn.Module):
    """obs (B, 2M) -> (B, 4M + 1): the positions, each UAV's rate share, its user share, and
    the sum rate over the static bound. Not trained, and no gradient flows through it."""

    def __init__(self, sc: Scenario, bound_per_slot: float) -> None:
        super().__init__()
        self.sc, self.users, self.m, self.bound = sc, sc.user_xy(), sc.uavs.count, bound_per_slot
        self.size = np.array(sc.size_m)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        xy = obs.detach().numpy().reshape(-1, self.m, 2) * self.size
        l2 = channel.distance_sq(xy, self.users, self.sc.uavs.height_m)  # (B, N, M)
        best = l2.argmin(-1)
        # a user's rate from its best UAV only (rate falls with distance): one log per user, not per pair
        served = channel.rate_from_dist_sq(np.take_along_axis(l2, best[..., None], -1)[..., 0], self.sc.channel)
        onehot = best[..., None] == np.arange(self.m)  # (B, N, M)
        per_uav = np.einsum("bn,bnm->bm", served, onehot)
        total = per_uav.sum(-1, keepdims=True)
        users = onehot.mean(-2)  # (B, M) share of the users each serves
        extra = np.concatenate([per_uav / total, users, total / self.bound], -1).astype(np.float32)
        return torch.cat([obs, torch.from_numpy(extra)], -1)


class PlanState(nn.Module):
    """obs (B, 2M) -> (B, 4M): the positions, and each UAV's offset to the slot the heuristic
    flies it to (``FlyToPlacement.targets``), over the area's size. Not trained."""

    def __init__(self, sc: Scenario, targets_xy: np.ndarray) -> None:
        super().__init__()
        size = np.array(sc.size_m)
        self.targets = torch.as_tensor(np.asarray(targets_xy) / size, dtype=torch.float32).reshape(-1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.cat([obs, self.targets - obs], -1)
