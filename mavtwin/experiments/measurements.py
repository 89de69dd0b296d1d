"""The sweep's runs, kept as they finish: ``runs.jsonl`` in the output folder, one line a run.

A reproduce that stops (a crash, a killed job) loses no finished run: started again with the
same output folder it trains only what is missing. A torn last line is dropped and retrained.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

from mavtwin.agent.seeds import SEED_STREAM
from mavtwin.agent.td_step import resolve_precision
from mavtwin.experiments.design import Plan, Point
from mavtwin.experiments.sweep import CURVE_BASIS, RunSpec, run_all


def spec_of(r: dict) -> RunSpec:
    """The spec of a kept run; fields newer than the line have their defaults (KeyError: not a run)."""
    defaults = asdict(RunSpec(0, 0.0, 0, 1))
    return RunSpec(**{f: r[f] if f in ("physical", "delta", "seed", "steps") else r.get(f, defaults[f]) for f in defaults})


def _key(spec: RunSpec) -> str:
    return json.dumps(asdict(spec), sort_keys=True)


class Measurements:
    def __init__(self, out: Path, plan: Plan, scenario: str, workers: int | None, ray_address: str | None, log) -> None:
        self.file, self.plan, self.scenario = out / "runs.jsonl", plan, scenario
        self.workers, self.ray_address, self.log = workers, ray_address, log
        self.done: dict[str, dict] = {}
        self.kept = 0
        """Runs found in runs.jsonl at the start, not trained by this invocation."""
        if self.file.exists():
            torn, stale = 0, []
            for line in self.file.read_text().splitlines():
                try:
                    r = json.loads(line)
                    key = _key(spec_of(r))
                except (json.JSONDecodeError, TypeError, KeyError):
                    torn += 1  # torn by a crash mid-write, or not a run: retrained
                    continue
                if r.get("curve_basis") != CURVE_BASIS or r.get("seed_stream") != SEED_STREAM:
                    stale.append(line)  # its curve is the training basis, or its seed drew other numbers: retrained, set aside
                    continue
                self.done[key] = r
            if stale:
                with self.file.with_name("runs.stale.jsonl").open("a") as f:
                    f.write("".join(ln + "\n" for ln in stale))
                log(f"  {len(stale)} runs in {self.file} were made before the physical-space curve or under another seed rule "
                    f"than {SEED_STREAM}: set aside in runs.stale.jsonl and trained again")
            if torn or stale:  # rewrite without them, so that what is appended next starts on a line of its own
                tmp = self.file.with_suffix(".tmp")
                tmp.write_text("".join(json.dumps(r) + "\n" for r in self.done.values()))
                os.replace(tmp, self.file)
            self.kept = len(self.done)
            if self.done:
                log(f"  {len(self.done)} runs already in {self.file}: kept" + (f"; {torn} unreadable line(s) dropped" if torn else ""))

    def spec(self, p: Point, seed: int) -> RunSpec:
        """A point is (K, δ, noise model), with a fourth element whether the twin calibrates, and a
        fifth the K schedule (K is then its first K)."""
        k, d, model, *more = p
        return RunSpec(k, d, seed, self.plan.steps, self.plan.n_envs, self.scenario, model, *more[:1], preset=self.plan.preset,
                       precision=resolve_precision(self.plan.precision), schedule=more[1] if len(more) > 1 else "")

    def complete(self) -> list[Point]:
        """Every point kept under every seed of the plan (its budget, worlds, preset and
        precision): what can be compared without training anything."""
        seeds: dict[Point, set] = {}
        for r in self.done.values():
            spec = spec_of(r)
            p = (spec.physical, spec.delta, spec.noise_model, spec.calibrate) + ((spec.schedule,) if spec.schedule else ())
            if spec == self.spec(p, spec.seed):
                seeds.setdefault(p, set()).add(spec.seed)
        return [p for p, s in seeds.items() if s >= set(self.plan.seeds)]

    def _append(self, r: dict) -> None:
        with self.file.open("a") as f:
            f.write(json.dumps(r) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def measure(self, points: list[Point], stage: str) -> dict[Point, list[dict]]:
        """Every point under every seed, in the plan's seed order."""
        specs = [self.spec(p, s) for p in points for s in self.plan.seeds]
        todo = list({_key(s): s for s in specs if _key(s) not in self.done}.values())
        self.log(f"{stage}: {len(points)} points x {len(self.plan.seeds)} seeds, {len(todo)} runs to train")
        step = max(1, len(todo) // 10)

        def got(i: int, n: int, r: dict) -> None:
            self._append(r)
            if i % step == 0 or i == n:
                self.log(f"  run {i}/{n}")

        for s, r in zip(todo, run_all(todo, self.workers, self.ray_address, progress=got)):
            self.done[_key(s)] = r
        return {p: [self.done[_key(self.spec(p, s))] for s in self.plan.seeds] for p in points}
