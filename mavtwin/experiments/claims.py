"""What a reproduce measured, and the paper's claims judged on it: each claim one paired
difference over the plan's seeds, under the one rule of ``stats.paired``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavtwin.experiments import break_even
from mavtwin.experiments.design import PER_PAIR, REWARD, Plan, Point, label
from mavtwin.experiments.g_check import best_measured, in_space
from mavtwin.experiments.stats import Paired, paired
from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility, terms
from mavtwin.model.scenario import Scenario
from mavtwin.planner.surrogate import Surrogate


@dataclass(frozen=True)
class Claim:
    key: str
    figure: str
    statement: str
    comparison: str
    result: Paired


@dataclass
class Results:
    sc: Scenario
    plan: Plan
    mc: MeasuredCosts
    calibration: dict
    by: dict[Point, list[dict]]
    """Every measured point's runs, in the plan's seed order."""
    sur: Surrogate
    ref: Weights
    tol: dict
    d2: float
    """Fig 2's second δ: the first grid δ past the per-pair 1 % tolerance."""
    choices: dict
    """(weight, factor) -> the weights, G's raw choice, its snapped ``proposal``, the measured
    ``candidates``, G's ``point`` (the best measured candidate), the oracle's."""
    fixed: Point
    bound: float
    heuristic: float
    floor: float = 0.0
    """Random headings flown in the physical space, per slot."""

    @property
    def m(self) -> int:
        return self.sc.uavs.count

    @property
    def world(self) -> bool:
        """Whether the physical space is a true world the twin's model gets wrong."""
        return self.sc.twin.physical_rates == "reported"

    @property
    def allp(self) -> Point:
        return (self.m, 0.0, PER_PAIR)

    @property
    def mean_pair_rate(self) -> float:
        """A user's mean rate from its serving UAV at the static optimum: what per-pair noise is added to."""
        return self.bound / self.sc.users.count

    def R(self, p: Point) -> np.ndarray:
        return np.array([r["sum_rate"] for r in self.by[p]])

    def U(self, p: Point, w: Weights) -> np.ndarray:
        return np.asarray(planned_utility(w.array(), self.R(p), p[0], p[1], self.mc, self.m), dtype=float)

    def bias(self, p: Point) -> np.ndarray:
        return np.array([r["twin_bias_per_slot"] for r in self.by[p]])

    def default_point(self) -> Point:
        return self.choices[("alpha", 1.0)]["point"]

    def label(self, p: Point) -> str:
        return label(p, self.m)

    def grid(self, model: str) -> tuple[float, ...]:
        return self.plan.per_pair_deltas if model == PER_PAIR else self.plan.reward_deltas

    def space(self) -> list[Point]:
        """Every measured point inside G's space."""
        return [p for p in self.by if in_space(p, self.sur)]

    def sweep(self, field: str) -> dict:
        """Figs 5-6: per factor, every strategy's measured utility per seed (G's choice, its
        surrogate proposal, the two baselines, the best measured point of G's space and the
        best other than G's), G's predicted one, the oracle's, and the check of G."""
        rows = []
        for f in self.plan.factors:
            c = self.choices[(field, f)]
            w, p = c["weights"], c["point"]
            U = {q: self.U(q, w) for q in self.space()}
            best = best_measured(U, U)
            other = best_measured(U, [q for q in U if q != p]) if len(U) > 1 else best
            rivals = {"all-physical": self.U(self.allp, w), "fixed twin": self.U(self.fixed, w), "best other measured": U[other]}
            gk, gd = c["g"]
            rows.append({"x": float(getattr(w, field)), "factor": f, "g_point": p, "g": self.U(p, w), "proposal": c["proposal"],
                         "g_proposal": self.U(c["proposal"], w), **rivals, "best_point": best, "best": U[best], "other_point": other,
                         "best_rival": max(rivals, key=lambda b: rivals[b].mean()),
                         "check": paired(self.U(p, w), U[best], 1, self.plan.resolve),
                         "proposal_check": paired(self.U(c["proposal"], w), U[best], 1, self.plan.resolve),
                         "g_predicted": float(planned_utility(w.array(), self.sur.predict(gk, gd), gk, gd, self.mc, self.m)),
                         "oracle": c["oracle"]})
        return {"field": field, "rows": rows}

    def break_even(self) -> dict:
        """Per K: the best measured δ at the scenario's weights (free of the price), the prices
        of a physical UAV-slot at which G would choose K, and its tie with all-virtual."""
        w = self.ref.array()
        a_seeds, deltas = {}, {}
        for k in range(self.m + 1):
            pts = [p for p in self.by if p[0] == k and len(p) == 3 and p[2] == PER_PAIR]
            if not pts:
                continue
            a = {p: np.asarray(sum(t * s for t, s in zip(terms(w, self.R(p), k, p[1], 0.0, 0.0, self.m), (1, -1, -1))), dtype=float)
                 for p in pts}
            best = max(a, key=lambda p: a[p].mean())
            a_seeds[k], deltas[k] = a[best], best[1]
        price = self.ref.per_kbyte * self.mc.kbyte_per_uav_slot + self.ref.per_kjoule * self.mc.kjoule_per_uav_slot
        rows = break_even.table(a_seeds, deltas, self.mc.transitions, price)
        # the whole price of a physical UAV over a run, zeta with it: what K must not cost for it to beat all-virtual
        whole = break_even.tie_with_virtual({k: v + self.ref.zeta * k for k, v in a_seeds.items()}, 1) if 0 in a_seeds else {}
        for r in rows:
            r["tie_per_uav"] = whole.get(r["k"])
        return {"price": price, "transitions": self.mc.transitions, "per_uav_now": self.ref.zeta + self.mc.transitions * price,
                "rows": rows, "a": {k: float(v.mean()) for k, v in a_seeds.items()}}

    def claims(self) -> list[Claim]:
        m, allp, r = self.m, self.allp, self.plan.resolve
        out = []
        for d, when in ((self.plan.paper_delta, "at the paper's δ"), (self.d2, "past the 1 % tolerance")):
            v = (0, d, PER_PAIR)
            out.append(Claim(f"fig2_{d:g}", "Fig 2", f"More virtual UAVs → worse convergence, {when} (δ = {d:g})",
                             f"R(all-physical) − R({m} virtual, δ = {d:g})", paired(self.R(allp), self.R(v), 1, r)))
        pp = self.plan.per_pair_deltas
        paper_range = [d for d in pp if d <= 10]
        spans = [(PER_PAIR, paper_range[0], paper_range[-1], "over the paper's range"),
                 (PER_PAIR, pp[0], pp[-1], "over the whole sweep"),
                 (REWARD, self.plan.reward_deltas[0], self.plan.reward_deltas[-1], "over the whole sweep")]
        for model, lo, hi, span in spans:
            out.append(Claim(f"fig3_{model}_{lo:g}_{hi:g}", "Fig 3", f"More noise → worse convergence ({model} noise, {span})",
                             f"R({m} virtual, δ = {lo:g}) − R(δ = {hi:g})",
                             paired(self.R((0, lo, model)), self.R((0, hi, model)), 1, r)))
        g = self.default_point()
        out.append(Claim("fig4", "Fig 4", "The twin beats all-physical on utility (default weights)",
                         f"U(G's choice: {self.label(g)}) − U(all-physical)", paired(self.U(g, self.ref), self.U(allp, self.ref), 1, r)))
        for field, fig in (("alpha", "Fig 5"), ("beta", "Fig 6")):
            rows = self.sweep(field)["rows"]
            d = np.mean([row["g"] - row[row["best_rival"]] for row in rows], axis=0)
            out.append(Claim(f"fig{5 if field == 'alpha' else 6}", fig, f"G's choice is best across {field}",
                             f"U(G's choice) − U(the best of all-physical, the fixed twin and the best other measured point), "
                             f"averaged over the {len(rows)} values of {field}", paired(d, np.zeros_like(d), 1, r)))
        return out

    def choices_json(self) -> dict:
        def js(c):
            return {"weights": vars(c["weights"]), "g": list(c["g"]), "proposal": list(c["proposal"]),
                    "candidates": [list(p) for p in c["candidates"]], "measured_point": list(c["point"]), "oracle": c["oracle"]}

        return {"choices": [{"weight": f, "factor": x, **js(c)} for (f, x), c in self.choices.items()]}
