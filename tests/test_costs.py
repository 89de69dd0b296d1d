"""The one utility formula, pinned to hand-computed values, and the report that shows each term."""

import math

import numpy as np
import pytest
import torch

from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility, priced, report, utility

W = Weights(eta=1.0, alpha=100.0, beta=-1.0, zeta=50.0, per_kbyte=0.01, per_kjoule=0.05)


def test_utility_is_pinned_to_a_hand_computed_value():
    # U = 1 * 2000 - 100 e^(-0.8) - 50 * 2 - 0.01 * 120 kB - 0.05 * 30 kJ
    hand = 2000.0 - 44.932896411722155 - 100.0 - 1.2 - 1.5
    assert utility(W.array(), 2000.0, 2, 0.8, 120.0, 30.0, 4) == pytest.approx(hand, abs=1e-9)
    # all-physical: no twin to build, so no twin cost
    assert utility(W.array(), 2000.0, 4, 0.8, 120.0, 30.0, 4) == pytest.approx(2000.0 - 200.0 - 1.2 - 1.5, abs=1e-9)
    # a noisier twin is cheaper
    assert utility(W.array(), 2000.0, 0, 3.0, 0.0, 0.0, 4) > utility(W.array(), 2000.0, 0, 1.0, 0.0, 0.0, 4)


def test_the_planner_and_the_report_use_the_same_formula():
    mc = MeasuredCosts(kbyte_per_uav_slot=0.006, kjoule_per_uav_slot=0.0015, transitions=10_000)  # 60 kB, 15 kJ a UAV
    planned = planned_utility(W.array(), 2000.0, 2, 0.8, mc, 4)
    rep = report(W, 2000.0, 2, 0.8, 4, traffic_bytes=120_000, energy_j=30_000)
    assert rep.utility == pytest.approx(planned, abs=1e-9)
    # the torch form (G's gradients) gives the same number, and a relaxed K pays part of the twin
    t = planned_utility(torch.tensor(W.array()), torch.tensor(2000.0, dtype=torch.float64), torch.tensor(2.0, dtype=torch.float64),
                        torch.tensor(0.8, dtype=torch.float64), mc, 4)
    assert float(t) == pytest.approx(planned, abs=1e-9)
    relaxed = planned_utility(W.array(), 2000.0, np.array(3.5), 0.8, mc, 4)
    assert float(relaxed) == pytest.approx(2000.0 - 0.5 * 100 * math.exp(-0.8) - 175.0 - 0.01 * 210.0 - 0.05 * 52.5, abs=1e-9)


def test_report_shows_every_term_and_sums_to_utility():
    r = report(W, sum_rate=2000.0, k=2, delta=0.8, m=4, traffic_bytes=120_000, energy_j=30_000)
    expected = 2000.0 - 100 * math.exp(-0.8) - 100.0 - 1.2 - 1.5
    assert r.utility == pytest.approx(expected)
    assert r.as_dict()["utility"] == pytest.approx(expected)
    text = r.format()
    for label in ("performance", "twin", "physical", "traffic", "energy", "utility"):
        assert label in text
    assert "120.0 kB" in text and "30.00 kJ" in text


def test_costs_are_priced_per_physical_uav_slot():
    # 1 world of 128 flew K = 2 over 100 slots: 200 UAV-slots measured, for 2 x 12800 in the data
    assert priced(1000.0, 200, 2 * 12_800) == pytest.approx(128_000.0)
    with pytest.raises(ValueError, match="nothing was measured"):
        priced(1000.0, 0, 100)
    with pytest.raises(ValueError, match="kbyte_per_uav_slot"):
        MeasuredCosts(float("nan"), 0.0, 100)
    r = report(W, 2000.0, 2, 0.8, 4, traffic_bytes=128_000_000, energy_j=0.0,
               measured={"traffic_bytes": 1_000_000, "energy_j": 0.0, "uav_slots": 200, "priced_uav_slots": 25_600})
    assert r.traffic == pytest.approx(0.01 * 128_000) and r.measured_uav_slots == 200
    assert "priced over 25600 physical UAV-slots from 1000.0 kB" in r.format()
