"""Atomic checkpoints: write to a temporary file in the same folder, fsync, then rename.

A crash at any moment leaves either the previous checkpoint or the new one, never half of
one. A truncated or foreign file is reported as such, not as a pickle error.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import torch

from mavtwin.errors import UserError

NAME = "checkpoint.pt"
FORMAT = "mavtwin-dqn-2"  # 2: per-UAV headings end to end, the trainer in parts


class CheckpointError(UserError, RuntimeError):
    """No checkpoint, or a damaged or foreign one."""


def save(state: dict, run_dir: Path) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".checkpoint-", suffix=".tmp", dir=run_dir)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(state, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, run_dir / NAME)
        dfd = os.open(run_dir, os.O_RDONLY)
        try:
            os.fsync(dfd)  # the rename itself survives a power cut
        finally:
            os.close(dfd)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return run_dir / NAME


def load(run_dir: Path) -> dict:
    path = run_dir / NAME
    if not path.exists():
        raise CheckpointError(f"no checkpoint in {run_dir} (nothing to resume)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:
        raise CheckpointError(f"{path} is corrupt or not a mavtwin checkpoint: {type(exc).__name__}: {exc}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a mavtwin DQN checkpoint")
    return state


class Checkpointer:
    """Saves the training state every ``every`` transitions (at episode ends) into a run folder."""

    def __init__(self, run_dir: Path, every: int, steps: int) -> None:
        self.run_dir, self.every = run_dir, every
        self.next = steps + every

    def due(self, steps: int) -> bool:
        return steps >= self.next

    def save(self, state: dict, steps: int) -> Path:
        self.next = steps + self.every
        return save({"format": FORMAT, **state}, self.run_dir)
