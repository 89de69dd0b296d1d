"""Rate reports sized for a radio: the float report (DEBUG_FLOAT_ARRAY) against the compact one
(TUNNEL, 4 bits a rate), and no reports at all as the baseline.

Scenario: paper-shadowed (N = 100 users, M = 4, tau = 1 s), K = 2, every world on MAVLink
(``--worlds`` worlds, so every physical UAV the calibration and the reward read reports over
the wire), sim_vehicles --lockstep, one training run of ``--steps`` transitions per format under
one seed. Printed per format: bytes per physical UAV-slot (the slots phase, and the whole run
with bring-up and homing), as a ratio to the run without reports (paper: the same fleet and
streams, nothing reported); the training-basis R per slot over the run (what the reports
feed); the greedy policy's R in the physical space at the end; and the twin's calibration at
the end (the fitted exponent against the world's 2.3, g0, and the residual variance against
the reports). The compact report also at a period (``[twin] report_every``, ``--every``): one
report every few slots, the twin's model standing in between.

    .venv/bin/python benchmarks/bench_rate_reports.py [--steps 8000] [--worlds 8] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from mavtwin.agent.dqn import DQNConfig, train
from mavtwin.model import channel
from mavtwin.model.calibration import TwinChannel
from mavtwin.model.scenario import load
from mavtwin.oracle.truth import truth_of
from mavtwin.run import provenance
from mavtwin.twin.calibrator import Calibrator
from sim_vehicles.wire import compact_report


def one(scenario: str, steps: int, worlds: int, seed: int) -> dict:
    with tempfile.TemporaryDirectory() as d:
        cfg = DQNConfig(scenario=scenario, physical=2, n_envs=worlds, mavlink_worlds=worlds, steps=steps, seed=seed, select_every=0,
                        learning_starts=256, batch_size=64, curve_every=steps, checkpoint_every=10**9)
        r = train(cfg, run_dir=f"{d}/run")
        res = json.loads(Path(f"{d}/run/result.json").read_text())
    slots = res["training_measured_uav_slots"]
    cal = res.get("twin_calibration", {})
    basis = [h["train_basis_return"] for h in r.history]
    return {"slot_b": res["training_cost_phases"]["slots"]["traffic_bytes"] / slots, "all_b": res["training_traffic_bytes"] / slots,
            "basis_R": sum(basis) / len(basis) / 50, "physical_R": r.curve[-1]["physical_R"] if r.curve else float("nan"),
            "theta": cal.get("theta"), "g0_db": cal.get("g0_db"), "residual_var": cal.get("residual_var"),
            "stale": sum(res["training_staleness"].get("stale_reports", [])), "bad": sum(res["training_staleness"].get("bad_reports", []))}


def offline(sc, bits: int | None, episodes: int, seed: int, worlds: int = 8, k: int = 4, every: int = 1) -> dict:
    """The same flights reported as float32 (``bits`` None) or compact, one slot in ``every``:
    the twin calibrated on them, and its error against the truth at fresh positions (the twin's
    real delta); and the slot's sum rate (the reward's physical part) from the reports, against
    the truth's."""
    truth, users, h = truth_of(sc), sc.user_xy(), sc.uavs.height_m
    rng = np.random.default_rng(seed)
    size = np.array(sc.size_m)
    cal, model = Calibrator(sc), TwinChannel(sc.channel)
    xy = rng.uniform(0, 1, (worlds, k, 2)) * size
    sum_err = []
    for _ in range(episodes):
        for t in range(sc.episode.slots):  # a random walk at the UAVs' speed, inside the area
            turn = rng.uniform(0, 2 * np.pi, (worlds, k))
            xy = np.clip(xy + sc.uavs.speed_mps * sc.episode.tau_s * np.stack([np.cos(turn), np.sin(turn)], -1), 0, size)
            if (t + 1) % every:
                continue  # no report this slot: nothing to calibrate on
            true = truth.rates_by_uav(xy)
            rep = true.astype(np.float32).astype(float) if bits is None else np.array(
                [[_as_sent(row, bits) for row in w] for w in true])
            cal.observe(model, xy, rep)
            sum_err.append(channel.sum_rate(np.swapaxes(rep, -1, -2)) - channel.sum_rate(np.swapaxes(true, -1, -2)))
        model, _ = cal.episode_end(model)
    test = rng.uniform(0, 1, (500, k, 2)) * size
    d = model.rates_by_uav(test, users, h) - truth.rates_by_uav(test)
    e = np.abs(np.concatenate(sum_err))
    return {"delta": float((d * d).mean()), "theta": model.ch.theta, "g0_db": model.ch.g0_db,
            "sum_mean": float(e.mean()), "sum_max": float(e.max())}


def _as_sent(rates, bits: int):
    lo, step, q = compact_report.quantize(rates, bits)
    return lo + q * step


def training_runs(args) -> dict:
    with tempfile.TemporaryDirectory() as d:
        as_float = Path(d) / "paper-shadowed-float.toml"
        as_float.write_text('base = "paper-shadowed"\n\n[twin]\nreport_format = "float"\n')
        runs = {"none (paper)": one("paper", args.steps, args.worlds, args.seed),
                "float": one(str(as_float), args.steps, args.worlds, args.seed),
                "compact": one("paper-shadowed", args.steps, args.worlds, args.seed)}
        for every in args.every:
            sparse = Path(d) / f"paper-shadowed-every{every}.toml"
            sparse.write_text(f'base = "paper-shadowed"\n\n[twin]\nreport_every = {every}\n')
            runs[f"compact, every {every} slots"] = one(str(sparse), args.steps, args.worlds, args.seed)
        return runs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=8000)
    ap.add_argument("--worlds", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=10, help="episodes of the offline calibration comparison")
    ap.add_argument("--offline-only", action="store_true", help="skip the training runs")
    ap.add_argument("--every", type=int, nargs="*", default=[2, 5], help="report periods (slots) of the compact runs beside one a slot")
    args = ap.parse_args()
    print(provenance.line())
    sc = load("paper-shadowed")
    print(f"the same flights reported both ways (offline, paper-shadowed: {args.episodes} episodes of 8 worlds x K=4 random "
          "walks; the twin calibrated on the reports, its error against the world at 500 fresh placements):")
    print("| reports | twin's real delta after calibration | theta | g0 dB | slot sum rate from the reports − the truth's: mean / max |")
    print("| --- | --- | --- | --- | --- |")
    periods = [(f"compact, 4 bits, every {e} slots", 4, e) for e in args.every]
    for name, bits, every in (("float", None, 1), ("compact, 4 bits", 4, 1), ("compact, 8 bits", 8, 1), *periods):
        o = offline(sc, bits, args.episodes, args.seed, every=every)
        print(f"| {name} | {o['delta']:.4f} | {o['theta']:.3f} | {o['g0_db']:.2f} | {o['sum_mean']:.2f} / {o['sum_max']:.2f} |")
    if args.offline_only:
        return
    print(f"\ntraining over MAVLink: paper-shadowed, K=2, {args.worlds} worlds all on MAVLink ({2 * args.worlds} vehicles, "
          f"lockstep), {args.steps} transitions, seed {args.seed}:")
    runs = training_runs(args)
    base = runs["none (paper)"]
    print("| reports | B per UAV-slot, slots | whole run | ratio to none, slots / whole | training-basis R | physical R "
          "| theta (world 2.3) | g0 dB | residual var | stale, bad reports |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, r in runs.items():
        cal = ("—", "—", "—") if r["theta"] is None else (f"{r['theta']:.3f}", f"{r['g0_db']:.2f}", f"{r['residual_var']:.3f}")
        print(f"| {name} | {r['slot_b']:.1f} | {r['all_b']:.1f} | {r['slot_b'] / base['slot_b']:.2f} / {r['all_b'] / base['all_b']:.2f} "
              f"| {r['basis_R']:.1f} | {r['physical_R']:.1f} | {' | '.join(cal)} | {r['stale']}, {r['bad']} |")


if __name__ == "__main__":
    main()
