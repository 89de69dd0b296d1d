"""Learning quality: the DQN's greedy physical-space return as a share of the static bound,
per seed and per scenario, beside the model-based baselines (the fly-to-placement heuristic,
the one-step greedy planner, the receding-horizon beam planner and the whole-episode
trajectory planner, all on the noiseless model) and a random policy, and below the episode
upper bound (``model/episode_bound.py``: the most any policy can earn, so the lead over the
heuristic that any policy could reach).

Default: the paper scenario and its two other user layouts (paper-users1, paper-users2),
all-physical (K = M, no twin noise), 1M transitions, 128 batched envs, the 'tuned' preset,
seeds 0-9, two runs at a time of one torch thread each. ``--set key=value`` changes one
DQNConfig field (repeatable): that is how the ablations in docs/learning.md were run.

    .venv/bin/python benchmarks/bench_learning.py [--scenarios paper,paper-users1] [--seeds 0-9]
        [--steps 1000000] [--preset tuned|paper] [--set n_step=1] [--jobs 2] [--horizon 3 --beam 16]
"""

from __future__ import annotations

import argparse
import ast
import statistics
from concurrent.futures import ProcessPoolExecutor, as_completed

from mavtwin.agent.dqn import DQNConfig, RunConfig, train
from mavtwin.model.baseline_table import named_baselines
from mavtwin.model.baselines import best_placement, random_return
from mavtwin.model.episode_bound import episode_bound
from mavtwin.model.scenario import load
from mavtwin.model.trajectory_plan import Trajectory
from mavtwin.run import provenance


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def _override(text: str) -> tuple[str, object]:
    key, _, value = text.partition("=")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def _one(job: tuple) -> tuple:
    scenario, seed, preset, steps, over = job
    sc = load(scenario)
    cfg = DQNConfig.preset(preset, **{"steps": steps, "n_envs": 128, "physical": sc.uavs.count, "delta": 0.0,
                                      "mavlink_worlds": 0, **over, "scenario": scenario, "seed": seed})
    r = train(cfg, RunConfig(threads=1))
    if r.share_of_bound is None:  # moving users: the static placement is the baselines' reference, not a bound
        return scenario, seed, 100 * r.physical_return / (best_placement(sc).sum_rate * sc.episode.slots), r.seconds
    return scenario, seed, 100 * r.share_of_bound, r.seconds


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", default="paper,paper-users1,paper-users2")
    ap.add_argument("--seeds", default="0-9", help="a list (0,1,2) or a range (0-9)")
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--preset", default="tuned")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a DQNConfig field (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time, one torch thread each")
    ap.add_argument("--horizon", type=int, default=3)
    ap.add_argument("--beam", type=int, default=16)
    args = ap.parse_args()
    over = dict(_override(s) for s in args.set)
    scenarios, seeds = args.scenarios.split(","), _seeds(args.seeds)
    print(provenance.line())
    print(f"K = M, delta = 0, preset {args.preset}, overrides {over or 'none'}, {args.steps} transitions, 128 envs, seeds {seeds}")
    base, ceiling = {}, {}
    for name in scenarios:
        sc = load(name)
        bound = best_placement(sc).sum_rate * sc.episode.slots
        base[name] = {k: 100 * v / bound for k, v in named_baselines(sc, args.horizon, args.beam).items()}
        base[name]["random"] = 100 * random_return(sc) / bound
        ceiling[name] = None if sc.moving else 100 * episode_bound(sc).upper / bound
        print(f"{name}: M={sc.uavs.count}, users.seed={sc.users.seed}; " + ";  ".join(f"{k} {v:.2f} %" for k, v in base[name].items())
              + (f";  episode upper bound {ceiling[name]:.2f} % (no policy leads the heuristic by more than "
                 f"{ceiling[name] - base[name]['heuristic']:+.2f})" if ceiling[name] is not None else
                 ";  the users move: every share is of the static placement for where they start (a reference, not a bound); "
                 "no episode upper bound"))
    jobs = [(name, seed, args.preset, args.steps, over) for name in scenarios for seed in seeds]
    done = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for fut in as_completed([pool.submit(_one, job) for job in jobs]):
            n, s, share, sec = fut.result()
            done[(n, s)] = (share, sec)
            print(f"  {n} seed {s}: {share:.2f} % ({sec:.0f} s)", flush=True)
    for name in scenarios:
        b = base[name]
        # the short-horizon planners (greedy, beam) apart from the whole-episode one
        short = {k: v for k, v in b.items() if k not in ("heuristic", "random", Trajectory.name)}
        best_name, traj = max(short, key=short.get), b[Trajectory.name]
        room = None if ceiling[name] is None else ceiling[name] - b["heuristic"]
        print(f"\n{name} (share of the static {'bound' if room is not None else 'placement for where the users start'}, %)")
        print(f"| seed | DQN | DQN - heuristic ({b['heuristic']:.2f}) | DQN - best short-horizon planner ({best_name}, {short[best_name]:.2f}) "
              f"| DQN - trajectory planner ({traj:.2f}) | share of the possible lead ({'none known' if room is None else f'{room:+.2f}'}) | s |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        shares = []
        for seed in seeds:
            share, sec = done[(name, seed)]
            shares.append(share)
            of_room = "n/a" if room is None else f"{100 * (share - b['heuristic']) / room:.0f} %"
            print(f"| {seed} | {share:.2f} | {share - b['heuristic']:+.2f} | {share - short[best_name]:+.2f} | {share - traj:+.2f} "
                  f"| {of_room} | {sec:.0f} |")
        lead = [s - b["heuristic"] for s in shares]
        print(f"mean {statistics.mean(shares):.2f}, median {statistics.median(shares):.2f}, min {min(shares):.2f}; "
              f"over the heuristic: mean {statistics.mean(lead):+.2f}, worst {min(lead):+.2f}; "
              f"seeds at or above it: {sum(x >= 0 for x in lead)} of {len(lead)}; "
              + ("no upper bound known (the users move)" if room is None else f"the upper bound {ceiling[name]:.2f} allows at most {room:+.2f}"))


if __name__ == "__main__":
    main()
