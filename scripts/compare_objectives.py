"""Train one policy per objective on one scenario and judge each greedy policy in the physical
space on every figure at once: R (the sum rate), the 5th-percentile and the worst user's mean
rate, Jain's index, and each objective's J, so a row's gain on its own objective shows beside
what it costs on the others (one basis per column).

Each run is all-physical and in-process (the noiseless physical space, no twin noise), so
the rows differ by their objective alone. Writes ``--out`` (JSON, with the commit and CPU)
and prints the table from it.

    .venv/bin/python scripts/compare_objectives.py [--scenario paper] [--steps 200000] [--seeds 0,1] \
        [--preset quality] [--out docs/results/objectives/paper.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

import numpy as np

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.dqn import train
from mavtwin.agent.rollout import rollout
from mavtwin.envs.physical_space import PhysicalSpace
from mavtwin.model import channel, fairness, objectives
from mavtwin.model.scenario import OBJECTIVES, load
from mavtwin.run.provenance import stamp

EPISODES = 8


def judge(sc, qnet) -> dict:
    """Every figure of the greedy policy over ``EPISODES`` physical-space episodes (their means)."""
    flown = rollout(qnet, PhysicalSpace(sc).worlds(EPISODES), np.arange(EPISODES), track=True)
    size = np.array(sc.size_m)
    xy = np.array(flown.track_obs[1:]).reshape(sc.episode.slots, EPISODES, -1, 2) * size  # the slot ends
    rows = []
    for e in range(EPISODES):
        r = channel.rates(xy[:, e], sc.user_xy(), sc.uavs.height_m, sc.channel)  # (slots, N, M)
        means = fairness.user_means(r)
        rows.append({**fairness.summary(r), **{f"J_{o}": objectives.episode_value(o, means, sc.user_weights(), sc.reward.rate_floor)
                                               for o in OBJECTIVES}})
    return {k: float(np.mean([row[k] for row in rows])) for k in rows[0]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--preset", default="quality", help="one without marginal credit or the heuristic guide, which are the sum rate's")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    base = load(args.scenario)
    runs = []
    for objective in OBJECTIVES:
        for seed in map(int, args.seeds.split(",")):
            with tempfile.TemporaryDirectory() as d:
                path = Path(d) / "sc.toml"
                path.write_text(f'base = "{base.source}"\n\n[reward]\nobjective = "{objective}"\n')
                sc = load(path)
                cfg = DQNConfig.preset(args.preset, scenario=str(path), physical=sc.uavs.count, steps=args.steps, seed=seed)
                res = train(cfg)
                runs.append({"objective": objective, "seed": seed, **judge(sc, res.qnet)})
                print(f"{objective} seed {seed}: " + ", ".join(f"{k} {v:.3f}" for k, v in runs[-1].items() if isinstance(v, float)),
                      flush=True)
    out = {**stamp(), "scenario": args.scenario, "steps": args.steps, "preset": args.preset, "episodes": EPISODES, "runs": runs}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(table(out))


def table(out: dict) -> str:
    """The medians over the seeds, one row per objective trained on, from the file's runs."""
    cols = ["sum_rate", "p5_user_rate", "min_user_rate", "jain_index"] + [f"J_{o}" for o in OBJECTIVES]
    lines = [f"scenario {out['scenario']}, preset {out['preset']}, {out['steps']} transitions, all UAVs physical, in-process; "
             f"medians over seeds of {out['episodes']} physical-space episodes each; commit {out['commit']}, {out['cpu']}",
             "| trained on | " + " | ".join(cols) + " |", "| --- |" + " --- |" * len(cols)]
    for o in OBJECTIVES:
        rs = [r for r in out["runs"] if r["objective"] == o]
        if rs:
            lines.append(f"| {o} ({len(rs)} seeds) | " + " | ".join(f"{statistics.median(r[c] for r in rs):.3f}" for c in cols) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
