"""The free-running session clock and the cost ledger: pure, with time as an argument."""

import pytest

from mavtwin.link.vehicle_clock import VehicleClock
from mavtwin.twin.cost_phases import CostLedger


def test_vehicle_clock_follows_the_vehicle_never_faster_than_the_wall():
    c = VehicleClock(wall_s=100.0)
    assert c.now(100.5) == pytest.approx(0.5)  # no time_boot_ms yet: wall time since the link opened
    c.heard(101.0, 40_000)  # a 20x SITL, 40 s after its boot
    assert c.now(101.0) == pytest.approx(40.0)
    c.heard(101.05, 41_000)  # 1 s of its time in 50 ms of wall
    assert c.now(101.05) == pytest.approx(41.0)
    assert c.now(101.10) == pytest.approx(41.05)  # between messages: the wall's pace
    # silent for 3 s of wall: 3 s of the clock (so loss takes 3 heartbeat periods at any speedup)
    assert c.now(104.05) == pytest.approx(44.0)
    c.heard(104.10, 42_000)  # a sample that lags the extrapolation: the clock does not go back
    assert c.now(104.10) == pytest.approx(44.0)
    c.heard(104.2, 1_000)  # restarted: its time began again
    assert c.now(104.2) == pytest.approx(1.0)
    c.heard(104.3, -1)  # no time in that message
    assert c.now(104.3) == pytest.approx(1.1)


def test_ledger_books_each_stretch_to_its_phase_and_sums_to_the_totals():
    led = CostLedger(2)
    led.switch("slots", [(100, 50.0), (120, 60.0)])
    led.switch("homing", [(300, 250.0), (330, 270.0)])
    led.switch("slots", [(400, 300.0), (420, 330.0)])
    split = led.split([(450, 320.0), (470, 350.0)])
    assert split["bring_up"] == {"traffic_bytes": 220, "energy_j": 110.0}
    assert split["homing"] == {"traffic_bytes": 190, "energy_j": 110.0}
    assert split["slots"] == {"traffic_bytes": 410 + 100, "energy_j": 410.0 + 40.0}
    assert split["landing"] == {"traffic_bytes": 0, "energy_j": 0.0}
    assert sum(p["traffic_bytes"] for p in split.values()) == 450 + 470
    assert sum(p["energy_j"] for p in split.values()) == pytest.approx(320.0 + 350.0)
    with pytest.raises(ValueError, match="unknown cost phase"):
        led.switch("taxi", [(0, 0.0)] * 2)
