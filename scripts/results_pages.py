"""Write the docs' generated result blocks from the committed result files, as
``cli_reference.py`` writes docs/cli.md from the parsers.

A page holds a block between ``<!-- results:NAME -->`` and ``<!-- /results:NAME -->``; this
script rewrites each block from its sources under docs/results/ (a reproduce's
``summary.json`` and ``measurements.json``, the main job's ``result.json`` and
``evaluation.json``, parity's JSON), and every figure names the commit and CPU that made it,
as its file says. ``tests/test_results_pages.py`` fails when a page and its sources disagree.

    .venv/bin/python scripts/results_pages.py          # rewrite the blocks
    .venv/bin/python scripts/results_pages.py --check  # exit 1 if a block is stale
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGES = (ROOT / "README.md", ROOT / "docs" / "experiments.md", ROOT / "docs" / "getting-started.md", ROOT / "docs" / "parity.md",
         ROOT / "docs" / "benchmarks.md", ROOT / "docs" / "guides" / "your-scenario.md", ROOT / "docs" / "speed.md",
         ROOT / "docs" / "rl-libraries.md", ROOT / "docs" / "world.md")
BLOCK = re.compile(r"(<!-- results:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /results:(?P=name) -->)", re.S)


def _json(rel: str) -> dict:
    path = RESULTS / rel
    if not path.is_file():
        raise SystemExit(f"results_pages: {path.relative_to(ROOT)} is missing: the block that quotes it cannot be written")
    return json.loads(path.read_text())


def _by(f: dict) -> str:
    return f"commit `{f['commit']}`, {f['cpu']}"


def _pm(p: dict) -> str:
    return f"{p['mean']:+.1f} ± {p['half']:.1f}"


def main_job_row() -> str:
    r, e = _json("main-job/result.json"), _json("main-job/evaluation.json")
    return (f"| the main job (K = 2, δ = 0.8, {r['steps']:,} transitions) | flown by 4 MAVLink vehicles: "
            f"{100 * e['return'] / r['bound_return']:.1f} % of the static bound, R = {e['sum_rate']:,.1f} per slot "
            f"({100 * r['share_of_bound']:.1f} % in-process), Jain's index {e['fairness']['jain_index']:.3f} ({_by(e)}) "
            "| [report](docs/results/main-job/report.md) |")


def paper_rows() -> list[str]:
    f = _json("reproduce-paper/summary.json")
    ph, g, n = f["past_heuristic"], f["g_check"], len(f["seeds"])
    above = sum(x > 0 for x in ph["per_seed"])
    fig2 = next(c for c in f["claims"] if c["key"].startswith("fig2"))
    link = "[summary](docs/results/reproduce-paper/summary.md)"
    return [f"| the paper's world, all-physical ({f['preset']} {f['precision']}, {f['steps']:,} transitions) | R − heuristic "
            f"{_pm(ph)} per slot over {n} seeds, above it on {above} of {n} ({_by(f)}) | {link} |",
            f"| the paper's claims there | fig 2 (virtual UAVs cost R): **{fig2['verdict']}**, {fig2['mean']:+.2f} "
            f"[{fig2['lo']:.2f}, {fig2['hi']:.2f}]; G measurably worse than a measured point at {len(g['worse_at'])} of "
            f"{g['weights']} weights ({_by(f)}) | {link} |"]


def world_row(scenario: str = "paper-urban") -> str:
    """All-physical against all-virtual at the paper's δ, paired over seeds, from the runs."""
    from mavtwin.experiments.stats import paired

    m = _json(f"reproduce-{scenario}/measurements.json")
    d0 = m["plan"]["paper_delta"]
    R = {}
    for r in m["runs"]:
        if r["noise_model"] == "per_pair":
            R.setdefault((r["physical"], r["delta"]), {})[r["seed"]] = r["sum_rate"]
    allp, virt = R[(max(k for k, _ in R), 0.0)], R[(0, d0)]
    seeds = sorted(set(allp) & set(virt))
    p = paired([allp[s] for s in seeds], [virt[s] for s in seeds])
    return (f"| the world behind the wire (`{scenario}`) | judged in the true world: all-physical beats all-virtual (δ = {d0:g}) "
            f"by {p.mean:+.2f} per slot [{p.lo:.2f}, {p.hi:.2f}] over {len(seeds)} seeds ({_by(m)}) "
            f"| [summary](docs/results/reproduce-{scenario}/summary.md) |")


PARITY_ROWS = (("north_10s_m", "distance flown north, 10 s from the first set-point", "m"),
               ("takeoff_s", "takeoff: NAV_TAKEOFF ACK to 4.5 m", "s"),
               ("homing_s", "homing time", "s"), ("homing_energy_j", "homing energy", "J"),
               ("home_error_m", "home error after homing", "m"),
               ("bring_up_energy_j", "bring-up energy", "J"), ("bring_up_traffic_b", "bring-up traffic", "B"),
               ("slot_traffic_b", "slot traffic per UAV-slot (`fly_sitl`)", "B"),
               ("eval_return", "evaluation: return R, one 10-slot episode", ""),
               ("eval_bring_up_traffic_b", "evaluation: bring-up traffic", "B"),
               ("eval_slot_traffic_b", "evaluation: slot traffic per UAV-slot", "B"),
               ("eval_slot_energy_j", "evaluation: slot energy per UAV-slot", "J"),
               ("mavsdk_takeoff_s", "MAVSDK: takeoff to 4.5 m", "s"), ("mavsdk_leg_m", "MAVSDK: 5 s offboard leg at 2 m/s", "m"),
               ("mavsdk_overshoot_m", "MAVSDK: overshoot after the leg", "m"))
REPEATS = 0.05
"""A row the autopilot repeats: its runs' spread (max - min) within this share of their median."""


def _parity_runs(name: str) -> list[dict]:
    files = sorted((RESULTS / "parity").glob(f"{name}-*.json"), key=lambda p: int(p.stem.rsplit("-", 1)[1]))  # by run number
    runs = [json.loads(p.read_text()) for p in files]
    if not runs:
        raise SystemExit(f"results_pages: no docs/results/parity/{name}-*.json: the block that quotes them cannot be written")
    return runs


def _cell(xs: list[float], unit: str) -> str:
    fmt = (lambda x: f"{x:,.0f}") if max(abs(x) for x in xs) >= 1000 else (lambda x: f"{x:.2f}")
    one = fmt(statistics.median(xs)) + (f" {unit}" if unit else "")
    return one if len(set(xs)) == 1 else f"{one} ({fmt(min(xs))}–{fmt(max(xs))})"


SIM_SINCE = {"px4-1x": (8, "the px4 flavour took PX4 SITL's idle thrust in ATTITUDE_TARGET and its arming settle window"),
             "arducopter": (7, "the ardupilot flavour took ArduCopter's approach to a position target")}
"""Runs whose simulator side is the simulator as it is: from this run number on, and why."""


def _with_sims(name: str) -> tuple[list[dict], list[dict], int, str]:
    """Every parity run, the runs of the simulator as it is (``SIM_SINCE``), and from which run on and why."""
    runs = _parity_runs(name)
    first, why = SIM_SINCE.get(name, (1, ""))
    return runs, runs[first - 1:], first, why


def parity_table(name: str) -> list[str]:
    """The median of each row over the runs, with its range, the simulator's (over the runs of
    the simulator as it is, ``SIM_SINCE``) against the autopilot's, and whether the autopilot
    repeats the row within ``REPEATS``."""
    runs, sims, first, why = _with_sims(name)
    commits = sorted({r["commit"] for r in runs})
    out = [f"{len(runs)} runs at {runs[0]['speedup']:g}× (commit{'s' if len(commits) > 1 else ''} "
           f"{', '.join(f'`{c}`' for c in commits)}, {runs[0]['cpu']}): median (range)"
           + (f"; the simulator's column from runs {first}–{len(runs)}, since {why}." if first > 1 else "."), "",
           f"| quantity | {runs[0]['autopilot']['autopilot']} SITL | simulator | difference of the medians | SITL repeats it (spread ≤ {100 * REPEATS:g} %) |",
           "| --- | ---: | ---: | ---: | --- |"]
    for key, label, unit in PARITY_ROWS:
        ap = [r["autopilot"][key] for r in runs if isinstance(r["autopilot"].get(key), (int, float))]
        sim = [r["sim"][key] for r in sims if isinstance(r["sim"].get(key), (int, float))]
        if not ap or not sim:
            continue
        ma, ms = statistics.median(ap), statistics.median(sim)
        diff = f"{ms - ma:+.2f} {unit}" if key == "home_error_m" else (f"{100 * (ms - ma) / ma:+.1f} %" if ma else "—")
        spread = (max(ap) - min(ap)) / abs(ma) if ma else 0.0
        out.append(f"| {label} | {_cell(ap, unit)} | {_cell(sim, unit)} | {diff} | {'yes' if spread <= REPEATS else f'no ({100 * spread:.0f} %)'} |")
    return out


def parity_row() -> str:
    runs, sims, _, _ = _with_sims("arducopter")
    med = {k: (statistics.median([r["autopilot"][k] for r in runs]), statistics.median([r["sim"][k] for r in sims]))
           for k in ("north_10s_m", "takeoff_s", "homing_s", "slot_traffic_b")}

    def off(key: str) -> str:
        a, s = med[key]
        return f"{100 * (s - a) / a:+.1f} %"

    return (f"| parity with {runs[0]['autopilot']['autopilot']} SITL ({runs[0]['speedup']:g}×, median of {len(runs)}) | the "
            f"simulator against it: 10 s leg {off('north_10s_m')}, takeoff {off('takeoff_s')}, homing {off('homing_s')}, slot "
            f"traffic {off('slot_traffic_b')} ({_by(runs[-1])}) | [parity](docs/parity.md) |")


def scale_row() -> str:
    """How much of the rate asked one simulator core delivers at each fleet size, from bench_fleet_rates' table."""
    b = _json("benchmarks/bench_fleet_rates.json")
    rows = [(int(m.group(1)), float(m.group(2))) for m in re.finditer(r"^\s*(\d+)\s+\d+\s+\d+\s+([\d.]+)\s*$", b["output"], re.M)]
    if not rows:
        raise SystemExit("results_pages: docs/results/benchmarks/bench_fleet_rates.json holds no table of fleet sizes")
    return ("| scale | one simulator core, 3 streams × 10 Hz a vehicle: " + ", ".join(f"{n} vehicles at {r:.3f}" for n, r in rows)
            + f" of the rate asked ({_by(b)}) | [benchmarks](docs/benchmarks.md#bench_fleet_rates) |")


def vector_row() -> str:
    """The Gymnasium vector env against the trainer's own step and a SyncVectorEnv, from bench_vector's output."""
    b = _json("benchmarks/bench_vector.json")
    ours = re.search(r"^\| Gymnasium vector env \(make_vec\) \| [\d,]+ \| ([\d.]+)x \|", b["output"], re.M).group(1)
    sync = re.search(r"^vector env / SyncVectorEnv: ([\d.]+)x", b["output"], re.M).group(1)
    return (f"| every RL library | the Gymnasium vector env at {ours}× the trainer's own throughput, {sync}× a `SyncVectorEnv` "
            f"({_by(b)}) | [benchmarks](docs/benchmarks.md#bench_vector) |")


def sb3_row() -> str:
    """The trainer against Stable-Baselines3's DQN at matched hyperparameters, from bench_sb3's table."""
    b = _json("benchmarks/bench_sb3.json")

    def row(agent: str) -> tuple[str, str]:
        m = re.search(rf"^{re.escape(agent)}\s+\d+\s+([\d.]+)\s+([\d.]+)\s*$", b["output"], re.M)
        if m is None:
            raise SystemExit(f"results_pages: bench_sb3.json has no row {agent!r}")
        return m.group(1), m.group(2)

    (fp32, r32), (bf16, _), (_, r_sb3) = row("mavtwin (matched)"), row("mavtwin (matched, bf16)"), row("SB3, 1 env")
    return (f"| speed | {fp32}× Stable-Baselines3's DQN (one env) at matched hyperparameters in fp32, {bf16}× in bf16; returns "
            f"{r32} against SB3's {r_sb3} % of the bound ({_by(b)}) | [speed](docs/speed.md#against-stable-baselines3) |")


def headline() -> list[str]:
    return ["| result | figure | where |", "| --- | --- | --- |", main_job_row(), *paper_rows(), world_row(), parity_row(),
            sb3_row(), vector_row(), scale_row()]


def default_budget() -> list[str]:
    """experiments.md: the fp32 paper reproduce's all-physical arm per seed, from its summary."""
    f = _json("reproduce-paper/summary.json")
    ph = f["past_heuristic"]
    return [f"Made by {_by(f)}: {f['preset']} in {f['precision']}, {f['steps']:,} transitions, seeds {f['seeds']}. Static bound "
            f"{f['bound']:.1f}, fly-to-placement heuristic {f['heuristic']:.1f}, random headings {f['random_headings']:.1f} per slot.",
            "", "| seed | " + " | ".join(str(s) for s in f["seeds"]) + " | mean ± 95 % |",
            "| --- |" + " --- |" * (len(f["seeds"]) + 1),
            "| R − heuristic | " + " | ".join(f"{x:+.1f}" for x in ph["per_seed"]) + f" | {_pm(ph)} |", ""]


def main_job_output() -> list[str]:
    """getting-started.md: the committed main job's figures and its printed cost report."""
    r, e = _json("main-job/result.json"), _json("main-job/evaluation.json")
    kb = lambda p: f"{p['traffic_bytes'] / 1000:.1f} kB, {p['energy_j'] / 1000:.2f} kJ"  # noqa: E731
    rows = [f"| {name.replace('_', '-')} | {kb(r['training_cost_phases'][name])} | {kb(e['evaluation_cost_phases'].get(name, {'traffic_bytes': 0, 'energy_j': 0.0}))} |"
            for name in r["training_cost_phases"]]
    return [f"The committed run ([its report](results/main-job/report.md)), trained by {_by(r)}: {r['steps']:,} transitions in "
            f"{r['seconds']:.0f} s of training, each physical vehicle on {max(r['training_packs'])} packs. In-process, the "
            f"physical space gives {r['physical_return']:.0f} ({100 * r['share_of_bound']:.1f} % of the static bound × "
            f"{e['slots']} slots); flown by 4 MAVLink vehicles, {e['return']:.0f} ({100 * e['return'] / r['bound_return']:.1f} %), "
            f"R = {e['sum_rate']:.1f} per slot. Its cost report, as printed:", "", "```", e["report"], "```", "",
            "| phase | training (measured) | the evaluation flight (not priced) |", "| --- | --- | --- |", *rows]


def benchmark_outputs() -> list[str]:
    """docs/benchmarks.md: each recorded benchmark's own output (``scripts/bench_record.py``),
    with its command, date, commit and CPU: the page quotes the benchmark, not a hand."""
    out = []
    for path in sorted((RESULTS / "benchmarks").glob("*.json")):
        out += [f"### {path.stem}", "", *bench_output(path.stem[len("bench_"):]), ""]
    if not out:
        raise SystemExit("results_pages: no docs/results/benchmarks/*.json: run scripts/bench_record.py first")
    return out[:-1]


def objectives_table(scenario: str = "paper-hotspots") -> list[str]:
    """guides/your-scenario.md: one policy per objective, judged on every figure (medians over
    the seeds, ``scripts/compare_objectives.py``)."""
    f = _json(f"objectives/{scenario}.json")
    cols = (("sum_rate", "R"), ("p5_user_rate", "5th-percentile user"), ("min_user_rate", "worst user"), ("jain_index", "Jain"),
            ("J_proportional-fair", "J proportional fair"))
    seeds = sorted({r["seed"] for r in f["runs"]})
    out = [f"`{scenario}`, preset {f['preset']}, {f['steps']:,} transitions, all UAVs physical, seeds {seeds[0]}–{seeds[-1]}, "
           f"medians of {f['episodes']} physical-space episodes each ({_by(f)}; `docs/results/objectives/{scenario}.json`):", "",
           "| trained on | " + " | ".join(c for _, c in cols) + " |", "| --- |" + " ---: |" * len(cols)]
    for objective in dict.fromkeys(r["objective"] for r in f["runs"]):
        rs = [r for r in f["runs"] if r["objective"] == objective]
        out.append(f"| {objective} | " + " | ".join(f"{statistics.median(r[k] for r in rs):.{3 if k == 'jain_index' else 2}f}"
                                                  for k, _ in cols) + " |")
    return out


BUILDERS = {"headline": headline, "benchmarks": benchmark_outputs, "objectives": objectives_table, "default-budget": default_budget, "main-job-output": main_job_output,
            "parity-arducopter": lambda: parity_table("arducopter"), "parity-px4": lambda: parity_table("px4-1x")}


def bench_output(name: str) -> list[str]:
    """A ``bench-NAME`` block: that benchmark's recorded output as printed, with its command,
    date, commit and CPU (``docs/results/benchmarks/bench_NAME.json``)."""
    b = _json(f"benchmarks/bench_{name.replace('-', '_')}.json")
    cmd = " ".join([f".venv/bin/python benchmarks/{b['benchmark']}.py", *b["args"]])
    return [f"`{cmd}`, run on {b['date']} by {_by(b)}:", "", "```text", b["output"].rstrip(), "```"]


def render(text: str) -> str:
    def one(mt: re.Match) -> str:
        name = mt.group("name")
        if name.startswith("bench-"):
            return mt.group(1) + "\n".join(bench_output(name[len("bench-"):])) + "\n" + mt.group(4)
        if name not in BUILDERS:
            raise SystemExit(f"results_pages: no builder for the block {name!r}")
        return mt.group(1) + "\n".join(BUILDERS[name]()) + "\n" + mt.group(4)

    return BLOCK.sub(one, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check that every block is current (exit 1 if not)")
    args = ap.parse_args(argv)
    stale = []
    for page in PAGES:
        text = page.read_text()
        new = render(text)
        if new != text:
            stale.append(page.relative_to(ROOT))
            if not args.check:
                page.write_text(new)
    if args.check and stale:
        print(f"stale result blocks in {', '.join(map(str, stale))}: run scripts/results_pages.py", file=sys.stderr)
        return 1
    print(("rewrote " + ", ".join(map(str, stale))) if stale and not args.check else "every result block is current")
    return 0


if __name__ == "__main__":
    sys.exit(main())
