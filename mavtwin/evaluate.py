"""Fly a trained policy in the physical space (all M UAVs as MAVLink vehicles, no noise) and
price the run: sum rate, every cost term, utility.

The measured cost terms are those of *training*: the sync traffic and battery energy of the
physical UAVs while the agent learned (result.json), because that is what the twin saves.
The evaluation flight's own traffic and energy are reported beside them, not priced: every
configuration pays the same for it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from . import costs
from .agent.qnet import QNet
from .env import MixedFleetEnv
from .run_dir import RunDir
from .scenario import load


def load_policy(run: Path) -> tuple[QNet, dict]:
    f = run / "policy.pt"
    if not f.exists():
        raise FileNotFoundError(f"{run} has no policy.pt: train it to the end (or --resume it) first")
    saved = torch.load(f, map_location="cpu", weights_only=False)
    cfg = saved["config"]
    sc = load(cfg["scenario"])
    q = QNet(saved["obs_dim"], sc.uavs.count, cfg["head"], cfg["hidden"])
    q.load_state_dict(saved["qnet"])
    return q, cfg


def evaluate_run(run: str | Path, vehicles: list[str] | None = None, clock: str | None = None,
                 signing_key_file: str | None = None) -> dict:
    run = Path(run)
    RunDir(run).read_config()
    q, cfg = load_policy(run)
    sc = load(cfg["scenario"])
    env = MixedFleetEnv(sc, physical_space=True, vehicles=vehicles, clock=clock, launch=vehicles is None,
                        log_dir=str(run / "tlog" / "evaluate"), signing_key_file=signing_key_file)
    try:
        obs, _ = env.reset(seed=cfg["seed"])
        size = np.array([sc.area.width_m, sc.area.height_m])
        track = [(obs.reshape(-1, 2) * size).tolist()]
        total, slots, trunc, info = 0.0, 0, False, {}
        while not trunc:
            with torch.no_grad():
                heads = q.greedy(torch.as_tensor(obs[None])).numpy()[0]
            obs, _, _, trunc, info = env.step(int((heads * 4 ** np.arange(len(heads))).sum()))
            if "lost" in info:
                raise RuntimeError(f"evaluation stopped: {info['lost']}")
            total += info["sum_rate"]
            slots += 1
            track.append((obs.reshape(-1, 2) * size).tolist())
        traffic, energy, stale = env.fleet.traffic_bytes(), env.fleet.energy_j(), env.fleet.staleness()
    finally:
        env.close()
    r = total / slots
    trained = RunDir(run).read_result()
    rep = costs.report(sc.costs, r, cfg["physical"], cfg["delta"], traffic_bytes=trained.get("training_traffic_bytes", 0),
                       energy_j=trained.get("training_energy_j", 0.0), m=sc.uavs.count)
    out = {"run": str(run), "slots": slots, "return": total, **rep.as_dict(), "evaluation_traffic_bytes": traffic,
           "evaluation_energy_j": energy, "staleness": stale, "report": rep.format()}
    (run / "evaluation.json").write_text(json.dumps({**out, "trajectory_xy_m": track}) + "\n")
    return out
