"""Atomic checkpoints: write to a temporary file in the same folder, fsync, then rename.

A crash at any moment leaves either the previous checkpoint or the new one, never half of
one. A truncated or foreign file is reported as such, not as a pickle error.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import torch

NAME = "checkpoint.pt"


class CheckpointError(RuntimeError):
    pass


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
    if not isinstance(state, dict) or state.get("format") != "mavtwin-dqn-1":
        raise CheckpointError(f"{path} is not a mavtwin DQN checkpoint")
    return state
