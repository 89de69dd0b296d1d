"""Cost terms and utility: pure functions and the report that shows each term."""

import math

import pytest

from mavtwin.costs import energy_cost, physical_cost, report, traffic_cost, twin_cost
from mavtwin.scenario import load


def test_terms():
    assert twin_cost(100.0, -1.0, 0.0) == 100.0
    assert twin_cost(100.0, -1.0, 2.0) == pytest.approx(100.0 * math.exp(-2.0))
    assert twin_cost(100.0, -1.0, 3.0) < twin_cost(100.0, -1.0, 1.0)  # noisier twin, cheaper
    assert physical_cost(50.0, 3) == 150.0
    assert traffic_cost(0.01, 250_000) == pytest.approx(2.5)
    assert energy_cost(0.05, 40_000) == pytest.approx(2.0)


def test_report_shows_every_term_and_sums_to_utility():
    c = load("paper").costs
    r = report(c, sum_rate=2000.0, k=2, delta=0.8, traffic_bytes=120_000, energy_j=30_000)
    expected = 2000.0 - 100 * math.exp(-0.8) - 100.0 - 1.2 - 1.5
    assert r.utility == pytest.approx(expected)
    assert r.as_dict()["utility"] == pytest.approx(expected)
    text = r.format()
    for label in ("performance", "twin", "physical", "traffic", "energy", "utility"):
        assert label in text
    assert "120.0 kB" in text and "30.00 kJ" in text
