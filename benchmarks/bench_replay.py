"""Replay throughput: frames/s of ``mavtwin replay``'s reader against pymavlink's
``mavlogdump.py`` (the named baseline) on the same log, in the same run.

Log: the real ArduCopter SITL fixture (shared/fixtures/arducopter-sitl-guided-square.tlog,
17,571 frames) repeated --repeat times into one file. Timed:
- ``read``: every frame found and CRC-checked (``sim_vehicles.wire.tlog_read``);
- ``replay``: read plus the whole rebuild (tracks, legs, traffic, slot grid, sum rates) on
  the paper scenario, what ``mavtwin replay`` prints;
- ``mavlogdump.py -q``: parses every frame and prints none; its interpreter start-up
  (measured on an empty log) is subtracted.
Medians of --runs.

    .venv/bin/python benchmarks/bench_replay.py [--repeat 10] [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mavtwin.model.scenario import load
from mavtwin.tlog.replay import summarise
from sim_vehicles.wire.tlog_read import read

FIXTURE = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "arducopter-sitl-guided-square.tlog"  # from shared/fixtures


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    dump = str(Path(sys.executable).parent / "mavlogdump.py")
    sc = load("paper")
    with tempfile.TemporaryDirectory() as d:
        log, empty = Path(d) / "big.tlog", Path(d) / "empty.tlog"
        log.write_bytes(FIXTURE.read_bytes() * args.repeat)
        empty.write_bytes(b"")
        frames = len(read(log).frames)
        print(f"log: {FIXTURE.name} x {args.repeat} = {frames} frames, {log.stat().st_size} bytes; medians of {args.runs}")
        t_read = statistics.median(timed(lambda: read(log)) for _ in range(args.runs))
        t_replay = statistics.median(timed(lambda: summarise(read(log), sc)) for _ in range(args.runs))
        run = lambda p: subprocess.run([sys.executable, dump, "-q", str(p)], check=True, capture_output=True)
        t_start = statistics.median(timed(lambda: run(empty)) for _ in range(args.runs))
        t_dump = statistics.median(timed(lambda: run(log)) for _ in range(args.runs)) - t_start
    base = frames / t_dump
    print(f"{'path':<28}{'frames/s':>12}{'x mavlogdump':>14}")
    for name, t in (("mavtwin read", t_read), ("mavtwin replay (full)", t_replay), ("mavlogdump.py -q", t_dump)):
        print(f"{name:<28}{frames / t:>12.0f}{frames / t / base:>14.1f}")
    print(f"(mavlogdump start-up {t_start:.2f} s subtracted)")


if __name__ == "__main__":
    main()
