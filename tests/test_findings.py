"""Every sentence of a reproduce's summary follows from its numbers: the summariser fed
runs of one sign, then of the opposite sign, says opposite things; the findings, the
break-even price and G's check are pure functions checked on numbers worked by hand."""

import math

import numpy as np
import pytest

from mavtwin.experiments import break_even, findings
from mavtwin.experiments.design import PER_PAIR, QUICK, Plan
from mavtwin.experiments.g_check import best_measured, candidates, in_space, snapped_grid
from mavtwin.experiments.reproduce import decide
from mavtwin.experiments.summary import write_summary
from mavtwin.model.costs import MeasuredCosts, Weights
from mavtwin.model.scenario import load
from mavtwin.planner.surrogate import fit

PLAN = Plan(steps=6400, seeds=tuple(range(6)), n_envs=64, per_pair_deltas=(0.1, 0.8, 80.0, 8e3, 8e5), reward_deltas=(0.1, 8e3, 8e5),
            factors=(0.5, 1.0, 2.0))
HEURISTIC = 1982.7  # paper.toml's fly-to-placement heuristic, per slot


class SyntheticRuns:
    """Stands in for the sweep: a run's R falls with the virtual share and log δ (``sign`` +1),
    or rises (-1); per-pair noise biases the twin's reward upward (+1) or downward (-1)."""

    def __init__(self, sign: int) -> None:
        self.sign, self.kept = sign, 0
        self.asked: list[tuple] = []

    def run(self, p, seed: int) -> dict:
        k, d, model = p
        v = (4 - k) / 4
        # seeded by the point itself (hash() of a str differs between processes), so the runs are the same every time
        rng = np.random.default_rng([k, round(d * 1000), int(model == PER_PAIR), seed])
        r = HEURISTIC + self.sign * (8.0 - 12.0 * v * math.log10(1 + d / 0.1)) + rng.normal(0, 0.5)
        # reward noise without bias: +-0.01 by seed parity, mean 0 over an even number of seeds
        bias = self.sign * 3.0 * math.sqrt(d) if model == PER_PAIR else 0.01 * (1 - 2 * (seed % 2))
        return {"physical": k, "delta": d, "noise_model": model, "seed": seed, "sum_rate": r, "twin_bias_per_slot": bias,
                "curve": [r - 50, r], "curve_steps": [0, 6400]}

    def measure(self, points, stage):
        self.asked += list(points)
        return {p: [self.run(p, s) for s in PLAN.seeds] for p in points}


def _summary(tmp_path, sign: int) -> str:
    sc = load("paper")
    mc = MeasuredCosts(0.26, 0.55, PLAN.steps, 200)
    calib = {"mavlink_worlds": 1, "training_traffic_bytes": 52_000, "training_energy_j": 110_000, "training_measured_uav_slots": 200,
             "training_physical_uav_slots": PLAN.steps}
    res, _ = decide(sc, PLAN, mc, calib, SyntheticRuns(sign))
    return write_summary(tmp_path, res, 1.0, None).read_text()


def test_the_summary_changes_its_sentences_when_the_runs_change_sign(tmp_path):
    (tmp_path / "up").mkdir(), (tmp_path / "down").mkdir()
    up, down = _summary(tmp_path / "up", +1), _summary(tmp_path / "down", -1)
    assert "All-physical beats the fly-to-placement heuristic (1982.7) on every seed" in up
    assert "All-physical stays below the heuristic (1982.7)" in down and "do not beat a one-line rule" in down
    assert "do not beat a one-line rule" not in up
    fig2 = [ln for ln in up.splitlines() if ln.startswith("| Fig 2 | More virtual UAVs → worse convergence, at the paper's")]
    assert "**agrees**" in fig2[0]
    fig2 = [ln for ln in down.splitlines() if ln.startswith("| Fig 2 | More virtual UAVs → worse convergence, at the paper's")]
    assert "**disagrees**" in fig2[0]
    assert "**per_pair** noise biases the twin's reward upward at every δ" in up
    assert "**per_pair** noise biases the twin's reward downward" in down and "upward" not in down.split("**per_pair** noise")[1][:40]
    for s in (up, down):  # noise on the reward was drawn without bias: neither says it has one
        assert "**reward** noise shows no bias in the twin's reward at any δ" in s
        for section in ("## Past the heuristic", "## The paper's claims", "## G, checked against what was measured",
                        "## The price at which a physical UAV pays", "## The default trade-off"):
            assert section in s
    assert "ε ≥ 0.9" not in up + down  # no fixed sentence about how the floor was flown


def test_findings_follow_the_interval():
    assert findings.sign_of([1.0, 1.1, 0.9, 1.2]) == 1 and findings.sign_of([-1.0, -1.1, -0.9]) == -1
    assert findings.sign_of([1.0, -1.0, 0.5, -0.4]) == 0 and findings.sign_of([3.0]) == 0  # one seed: no interval
    ok, text = findings.past_heuristic([10.0, 11.0, 12.0], 5.0, [0, 1, 2])
    assert ok and "on every seed" in text and "+5.0, +6.0, +7.0" in text
    ok, text = findings.past_heuristic([10.0, 11.0, 4.0, 12.0, 11.0, 10.5], 5.0, range(6))
    assert not ok and "not on every seed" in text
    ok, text = findings.past_heuristic([1.0, 2.0, 1.5], 5.0, range(3))
    assert not ok and "stays below" in text
    assert "does not clear random headings" in findings.floor([100.0], [99.0, 101.0], [90.0, 91.0], 8e7, "per_pair")
    f = findings.floor([100.0], [200.0, 201.0, 199.0], [150.0, 151.0, 149.0], 8e7, "per_pair")
    assert "keeps 50 % of the way" in f and "above random headings" in f
    assert findings.corner(0, 0.1, 4, (0.1, 8e7)) and findings.corner(4, 0.0, 4, (0.1, 8e7))
    assert not findings.corner(0, 80.0, 4, (0.1, 8e7)) and not findings.corner(2, 0.1, 4, (0.1, 8e7))


def test_break_even_is_the_upper_envelope_of_lines_in_the_price():
    # U_K(p) = a_K - K T p with T = 10: K = 2 wins below p = 0.5, K = 1 between 0.5 and 1.5, K = 0 above 1.5
    a = {0: 100.0, 1: 115.0, 2: 120.0}
    r = break_even.chosen_ranges(a, 10)
    assert r[2] == (0.0, 0.5) and r[1] == (0.5, 1.5) and r[0] == (1.5, math.inf)
    assert [break_even.choice_at(a, 10, p) for p in (0.1, 0.7, 2.0)] == [2, 1, 0]
    # K = 1 is never the best when K = 2 gains more than twice as much
    r = break_even.chosen_ranges({0: 100.0, 1: 101.0, 2: 130.0}, 10)
    assert r[1][0] >= r[1][1]
    ties = break_even.tie_with_virtual({0: np.array([100.0, 100.0, 100.0]), 2: np.array([118.0, 120.0, 122.0])}, 10)
    price, lo, hi = ties[2]
    assert price == pytest.approx(1.0) and lo < 1.0 < hi
    rows = break_even.table({0: np.array([100.0, 100.0]), 1: np.array([110.0, 110.0])}, {0: 0.8, 1: 0.8}, 10, 0.5)
    assert rows[1]["chosen"] and rows[1]["hi_factor"] == pytest.approx(2.0) and rows[1]["u_at_price"] == pytest.approx(105.0)


def test_g_candidates_are_the_grid_points_the_surrogate_cannot_tell_apart():
    rng = np.random.default_rng(0)
    k = np.repeat([0, 1, 2, 3, 4], 12)
    d = np.tile([0.1, 1.0, 10.0, 100.0, 1e3, 1e4], 10)
    perf = 2000 - 5 * (4 - k) * np.log10(1 + d / 0.1) + rng.normal(0, 2, len(k))
    sur = fit(4, k, d, perf, seeds=np.tile(np.arange(6), 10))
    mc, w = MeasuredCosts(0.26, 0.55, 6400, 200), Weights.of(load("paper").costs)
    grid = snapped_grid(sur, 4)
    assert (4, 0.0, PER_PAIR) in grid and all(sur.inside(p[1]) for p in grid if p[0] < 4)
    c = candidates(sur, w, mc, 4, (0, 1.0, PER_PAIR), 3)
    assert c[0] == (0, 1.0, PER_PAIR) and 2 <= len(c) <= 4 and all(p in grid for p in c[1:])
    assert in_space((0, 1.0, PER_PAIR), sur) and not in_space((0, 1.0, "reward"), sur) and not in_space((0, 1.0, PER_PAIR, False), sur)
    assert best_measured({(0, 1.0, PER_PAIR): np.array([1.0, 2.0]), (4, 0.0, PER_PAIR): np.array([3.0, 3.0])}, [(0, 1.0, PER_PAIR), (4, 0.0, PER_PAIR)]) == (4, 0.0, PER_PAIR)


def test_quick_plan_still_valid():
    assert QUICK.resolve is False and len(QUICK.seeds) == 2
