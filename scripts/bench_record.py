"""Run one benchmark and keep what it printed as its result file, for the docs to quote.

    .venv/bin/python scripts/bench_record.py bench_replay [its arguments...]

Writes ``docs/results/benchmarks/<name>.json``: the benchmark, its arguments, the commit and
CPU that ran it (``mavtwin.run.provenance``), the date, and its whole output. The output is
also printed as it comes. ``scripts/results_pages.py`` writes docs/benchmarks.md's figures
from these files, so the page quotes each benchmark's own words and nothing typed by hand.
A benchmark that fails writes nothing.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from mavtwin.run.provenance import stamp  # noqa: E402

OUT = ROOT / "docs" / "results" / "benchmarks"


def main() -> int:
    if len(sys.argv) < 2 or not (ROOT / "benchmarks" / f"{sys.argv[1]}.py").is_file():
        names = ", ".join(sorted(p.stem for p in (ROOT / "benchmarks").glob("bench_*.py")))
        print(f"bench_record: name a benchmark: one of {names}", file=sys.stderr)
        return 2
    name, args = sys.argv[1], sys.argv[2:]
    proc = subprocess.Popen([sys.executable, str(ROOT / "benchmarks" / f"{name}.py"), *args], stdout=subprocess.PIPE, text=True)
    lines = []
    for line in proc.stdout:
        print(line, end="", flush=True)
        lines.append(line)
    if proc.wait() != 0:
        print(f"bench_record: {name} exited {proc.returncode}: nothing written", file=sys.stderr)
        return proc.returncode
    OUT.mkdir(parents=True, exist_ok=True)
    record = {"benchmark": name, "args": args, **stamp(), "date": datetime.date.today().isoformat(), "output": "".join(lines)}
    (OUT / f"{name}.json").write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
