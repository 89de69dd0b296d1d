"""A sweep's runs on a local Ray cluster against the local process pool: the figures to scale
the reproduce's time to a cluster of N cores.

Scenario: mavtwin/scenarios/paper.toml, the reproduce's default run (best-m4, 128 worlds,
``--precision auto``) at ``--steps`` transitions (default 300k, the default budget), K = 4
and K = 0 at δ = 0.8, seeds 0..S-1: 2S runs. **The named baseline** is the
process pool of ``--workers`` processes (default 2, the cores here). Ray runs the same
specs as tasks of one CPU on a head started with ``--num-cpus`` the same count, inside a
private network namespace (``unshare -rn``, loopback only), as ``tests/test_ray.py`` does.
Printed: each side's wall time, the runs' CPU time, the ratio Ray / pool, and the time the
default reproduce's runs would take on N one-CPU Ray workers, scaled from the measured
per-run time and Ray's measured overhead per task. Needs ``pip install 'mavtwin[ray]'``.

    .venv/bin/python benchmarks/bench_ray_sweep.py [--seeds 2] [--steps 300000] [--workers 2] [--sweep-runs 300]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mavtwin.agent.td_step import resolve_precision
from mavtwin.experiments.sweep import RunSpec, run_all

BIN = Path(sys.executable).parent


def specs(seeds: int, steps: int) -> list[RunSpec]:
    prec = resolve_precision("auto")
    return [RunSpec(k, 0.0 if k == 4 else 0.8, s, steps, 128, "paper", preset="best-m4", precision=prec) for k in (4, 0) for s in range(seeds)]


def on_ray(seeds: int, steps: int, workers: int, tmp: Path) -> dict:
    """Run the sweep from inside a private namespace with its own Ray head; its timing."""
    (tmp / "home").mkdir()
    inner = tmp / "inner.py"
    inner.write_text(f"""import json, sys, time
sys.path.insert(0, {str(Path(__file__).parent)!r})
from bench_ray_sweep import specs
from mavtwin.experiments.sweep import run_all
t = time.perf_counter()
out = run_all(specs({seeds}, {steps}), ray_address=sys.argv[1])
print(json.dumps({{"wall": time.perf_counter() - t, "cpu": sum(r["seconds"] for r in out), "returns": [r["physical_return"] for r in out]}}))
""")
    script = tmp / "ns.sh"
    script.write_text(f"""set -euo pipefail
ip link set lo up
export HOME={tmp / 'home'} RAY_USAGE_STATS_ENABLED=0
{BIN / 'ray'} get-auth-token --generate > /dev/null
port=$({sys.executable} -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
{BIN / 'ray'} start --head --num-cpus={workers} --include-dashboard=false --node-ip-address=127.0.0.1 --port=$port > {tmp / 'ray.log'} 2>&1
trap '{BIN / 'ray'} stop --force > /dev/null 2>&1' EXIT
{sys.executable} {inner} 127.0.0.1:$port
""")
    r = subprocess.run(["unshare", "-rn", "bash", str(script)], capture_output=True, text=True, timeout=3600)
    if r.returncode:
        sys.exit(f"the Ray side failed: {r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sweep-runs", type=int, default=300, help="runs of the sweep to scale to (a default reproduce's summary "
                    "says how many it trained)")
    a = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    n = 2 * a.seeds
    print(f"scenario paper.toml, best-m4 in {resolve_precision('auto')}, {a.steps} transitions, {n} runs, {a.workers} workers")
    t = time.perf_counter()
    pool = run_all(specs(a.seeds, a.steps), a.workers)
    pool_wall = time.perf_counter() - t
    pool_cpu = sum(r["seconds"] for r in pool)
    with tempfile.TemporaryDirectory() as d:
        ray = on_ray(a.seeds, a.steps, a.workers, Path(d))
    same = ray["returns"] == [r["physical_return"] for r in pool]
    print("| side | wall s | runs' CPU s | wall per run per worker |\n| --- | --- | --- | --- |")
    print(f"| process pool (baseline) | {pool_wall:.1f} | {pool_cpu:.1f} | {pool_wall * a.workers / n:.2f} |")
    print(f"| Ray, {a.workers} CPUs | {ray['wall']:.1f} | {ray['cpu']:.1f} | {ray['wall'] * a.workers / n:.2f} |")
    ratio = ray["wall"] / pool_wall
    overhead = max(0.0, (ray["wall"] - pool_wall) * a.workers / n)
    print(f"Ray / pool: {ratio:.2f}x wall; Ray's overhead per task {overhead:.2f} s; the same returns: {same}")
    per_run = pool_cpu / n * 300_000 / a.steps  # a default-budget run, one core
    for cores in (2, 16, 64, a.sweep_runs):
        waves = -(-a.sweep_runs // cores)  # every run is one task of one CPU
        print(f"  {a.sweep_runs} default-budget runs on {cores} Ray CPUs: about {waves * (per_run + overhead) / 60:.1f} min "
              f"of runs (+ the serial part), at {per_run:.0f} s a run")


if __name__ == "__main__":
    main()
