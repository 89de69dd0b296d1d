"""summary.json: the figures that summary.md states, as numbers, for the pages that quote a
reproduce (``scripts/results_pages.py`` builds the README's headline rows from it). Every
value here is computed by the same calls as summary.md's sentences, so the two cannot part."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from mavtwin.agent.td_step import resolve_precision
from mavtwin.experiments import findings
from mavtwin.experiments.claims import Results
from mavtwin.experiments.stats import DISAGREES, paired
from mavtwin.run.provenance import stamp


def _num(x: float) -> float | None:
    """JSON has no infinity or NaN: None stands for either (the pages say "beyond" or "none")."""
    return float(x) if math.isfinite(x) else None


def _p(p) -> dict:
    return {"mean": _num(p.mean), "half": _num(p.half), "lo": _num(p.lo), "hi": _num(p.hi), "verdict": p.verdict, "n": p.n}


def past_heuristic(res: Results) -> dict:
    d = np.asarray(res.R(res.allp), dtype=float) - res.heuristic
    return {"every_seed": bool((d > 0).all()), **_p(paired(d, np.zeros_like(d))), "per_seed": [float(x) for x in d]}


def g_check(res: Results) -> dict:
    worse = [f"{field} = {row['x']:g}" for field in ("alpha", "beta") for row in res.sweep(field)["rows"]
             if row["check"].verdict == DISAGREES]
    return {"worse_at": worse, "weights": 2 * len(res.plan.factors)}


def price(res: Results) -> dict:
    be = res.break_even()
    allp = next((r for r in be["rows"] if r["k"] == res.m), None)
    tie = None if allp is None else allp.get("tie_per_uav")
    return {"per_uav_now": be["per_uav_now"], "g_k_at_measured_price": findings.chosen_at_price(be)["k"],
            "all_physical_pays_below": None if tie is None else [_num(t) for t in tie]}


def facts(res: Results, seconds: float) -> dict:
    plan = res.plan
    return {**stamp(), "scenario": res.sc.name, "preset": plan.preset, "precision": resolve_precision(plan.precision),
            "steps": plan.steps, "seeds": list(plan.seeds), "resolved": plan.resolve, "seconds": seconds,
            "bound": res.bound, "heuristic": res.heuristic, "random_headings": res.floor,
            "all_physical": {"R": [float(x) for x in res.R(res.allp)]},
            "past_heuristic": past_heuristic(res),
            "claims": [{"key": c.key, "figure": c.figure, "statement": c.statement, **_p(c.result)} for c in res.claims()],
            "g_check": g_check(res), "price": price(res)}


def write_facts(out: Path, res: Results, seconds: float) -> Path:
    path = out / "summary.json"
    path.write_text(json.dumps(facts(res, seconds), indent=1) + "\n")
    return path
