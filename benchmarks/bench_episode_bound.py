"""How much room each user layout leaves over the heuristic: the episode upper bound
(``mavtwin/model/episode_bound.py``, the most any policy can earn) against the fly-to-placement
heuristic, per layout.

Scenario: the paper scenario with ``users.seed`` = each of ``--seeds`` (the 100 users drawn from
it; everything else paper.toml's). Per layout it prints the heuristic's and the bound's share of
the static bound (50 slots), the most any policy can lead the heuristic by, the bound's gap
(sum over slots of bound less the best placement found: 0 when each slot's maximum is exact)
and the time the bound took.

    .venv/bin/python benchmarks/bench_episode_bound.py [--seeds 0-12]
"""

from __future__ import annotations

import argparse
import time

from mavtwin.model.baselines import best_placement, heuristic_return
from mavtwin.model.episode_bound import episode_bound
from mavtwin.model.scenario import load


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0-12", help="users.seed values, A-B or A,B,...")
    args = ap.parse_args()
    seeds = range(int(args.seeds.split("-")[0]), int(args.seeds.split("-")[1]) + 1) if "-" in args.seeds else [int(s) for s in args.seeds.split(",")]
    paper = load("paper")
    print("scenario: paper.toml with users.seed = S; % of the static bound x 50 slots")
    print("| users.seed | heuristic | episode upper bound | most possible lead | gap | s |")
    print("| --- | --- | --- | --- | --- | --- |")
    leads = []
    for seed in seeds:
        sc = paper.replace(users__seed=seed)
        total = best_placement(sc).sum_rate * sc.episode.slots
        t0 = time.perf_counter()
        b = episode_bound(sc)
        sec = time.perf_counter() - t0
        h = heuristic_return(sc)
        leads.append(100 * (b.upper - h) / total)
        print(f"| {seed} | {100 * h / total:.2f} | {100 * b.upper / total:.2f} | {leads[-1]:+.2f} | {b.gap:.1e} | {sec:.1f} |", flush=True)
    print(f"a lead of +0.5 is possible on {sum(x >= 0.5 for x in leads)} of {len(leads)} layouts")


if __name__ == "__main__":
    main()
