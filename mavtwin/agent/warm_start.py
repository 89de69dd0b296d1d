"""Put logged transitions (``mavtwin replay --to-transitions``) in the replay buffer, as
one-step transitions with discount gamma."""

from __future__ import annotations

import torch

from mavtwin.agent.replay import Replay
from mavtwin.tlog.slots import load_transitions


def load_warm_start(replay: Replay, path, sc, scale: float, gamma: float, inputs=lambda x: x) -> int:
    """``inputs`` maps observations to what the replay keeps (``QNet.inputs``)."""
    tr = load_transitions(path, sc)
    n = len(tr["obs"])
    if n:
        replay.add(inputs(torch.as_tensor(tr["obs"])), torch.as_tensor(tr["heads"]), torch.as_tensor(tr["reward"] * scale),
                   inputs(torch.as_tensor(tr["next_obs"])), torch.full((n,), gamma))
    return n
