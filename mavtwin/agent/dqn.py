"""DQN over the mixed fleet: ``train(cfg)``.

It trains on ``MixedWorlds`` (E batched worlds: K noiseless UAVs, M-K virtual ones with the
twin's noise; the K physical UAVs of the first W worlds fly as MAVLink vehicles) and judges
the greedy policy in the physical space (every UAV noiseless). The reward is learned scaled
by the static-placement bound, so it lies in about [0, 1]; the raw sum rate is reported.
The run itself is ``trainer.Trainer`` (set-up, collect, learn, log, finish); its parts live
beside it: ``learner`` (acting, replay, TD updates), ``run_log`` (CSV, TensorBoard,
progress), ``checkpoint``, ``supervisor`` (lost vehicles), ``selection`` and
``physical_curve``.
"""

from __future__ import annotations

from pathlib import Path

from mavtwin.agent.config import DQNConfig, RunConfig
from mavtwin.agent.supervisor import TrainingStopped
from mavtwin.agent.threads import torch_threads
from mavtwin.agent.train_result import TrainResult
from mavtwin.agent.trainer import Trainer


def train(cfg: DQNConfig, run: RunConfig = RunConfig(), run_dir: Path | str | None = None, resume: bool = False,
          progress: bool = False, on_episode=None) -> TrainResult:
    """Train under ``run.threads`` torch threads; with ``run_dir``, write config, episode CSV,
    the physical-space curve, TensorBoard events and atomic checkpoints there, and with
    ``resume`` continue exactly where the last checkpoint left off.

    With ``cfg.mavlink_worlds`` W > 0 the physical UAVs of the first W worlds fly over
    MAVLink: ``run.vehicles`` (W*K URLs, world-major) and ``run.clock`` name them, or a
    lockstep fleet is launched. A lost vehicle is waited for (``run.rejoin_s``); if it does
    not come back, training stops with ``TrainingStopped`` after a checkpoint, and
    ``resume`` then starts the next episode. ``progress`` shows a progress display on
    stderr; ``on_episode(row)`` sees every episode row."""
    with torch_threads(run.threads):
        return Trainer(cfg, run, run_dir, resume, progress, on_episode).run_all()


__all__ = ["DQNConfig", "RunConfig", "TrainResult", "TrainingStopped", "train"]
