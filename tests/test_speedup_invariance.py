"""A free-running flight costs the same at any SITL speedup: slots, homing and the session's
timers run on the vehicle's clock (time_boot_ms), and the twin takes one sample per slot.
Run with -s to see the table (speedup, slot durations, energy and traffic per phase)."""

import numpy as np
import pytest
from conftest import QUICK_BOOT

from mavtwin.model.motion import move
from mavtwin.model.scenario import load
from mavtwin.twin.launch import FleetProcess
from mavtwin.twin.physical import PhysicalUAVs

SLOTS = 20


def fly(speedup: float) -> dict:
    """Two free-running vehicles, one fixed heading sequence, homing before and after."""
    sc = load("paper")
    with FleetProcess(2, "--speedup", f"{speedup:g}", "--param", QUICK_BOOT) as fp:
        uavs = PhysicalUAVs(sc, 1, 2, fp.urls)
        try:
            uavs.home()
            xy, last, slot_ms = uavs.xy(), [mir.position_ms for mir in uavs.fleet.mirrors], []
            for n in range(SLOTS):
                heads = np.array([[n % 4, (n + 1) % 4]])
                xy = uavs.fly(move(xy, heads, sc.uavs.speed_mps * sc.episode.tau_s, (sc.area.width_m, sc.area.height_m)))
                now = [mir.position_ms for mir in uavs.fleet.mirrors]
                slot_ms += [b - a for a, b in zip(last, now)]
                last = now
            uavs.home()
        finally:
            uavs.close()
        return {"slot_ms": slot_ms, **uavs.measured()}


# slow, both: at 20x on a loaded 2-core machine the twin's wall latency before the homing
# set-point is flown by the vehicle, and homing then ends one sample later (about 1 run in 4,
# +0.6 kJ): a known gap, in docs/link.md, not a pass to hide in the default run
@pytest.mark.slow
@pytest.mark.parametrize("speedups", [(5, 20), (1, 5, 20)])
def test_free_running_flight_is_the_same_at_any_speedup(speedups):
    runs = {s: fly(s) for s in speedups}
    for s, r in runs.items():
        ph = "  ".join(f"{p} {v['traffic_bytes']} B {v['energy_j'] / 1000:.1f} kJ" for p, v in r["phases"].items())
        print(f"speedup {s:>2}: slot {min(r['slot_ms'])}-{max(r['slot_ms'])} ms, {r['energy_j'] / 1000:.1f} kJ, "
              f"{r['traffic_bytes']} B; {ph}")
    for s, r in runs.items():
        # every slot lasts tau of vehicle time, within 2 %, and none was late or stale
        assert all(abs(d - 1000) <= 20 for d in r["slot_ms"]), (s, r["slot_ms"])
        st = r["staleness"]
        assert st["slots"] == SLOTS and sum(st["late_slots"]) == 0 and sum(st["stale_slots"]) == 0, (s, st)
        # the phases add up to the totals
        assert sum(p["traffic_bytes"] for p in r["phases"].values()) == r["traffic_bytes"]
        assert sum(p["energy_j"] for p in r["phases"].values()) == pytest.approx(r["energy_j"])
        assert r["phases"]["slots"]["energy_j"] > 0 and r["phases"]["homing"]["traffic_bytes"] > 0
    # the flight from the first slot on (slots, homing, landing) is the twin's doing: within 2 %
    for key in ("energy_j", "traffic_bytes"):
        flight = {s: sum(r["phases"][p][key] for p in ("slots", "homing", "landing")) for s, r in runs.items()}
        assert max(flight.values()) <= 1.02 * min(flight.values()), (key, flight)
    # bring-up too, within 10 %, as on SITL: the vehicles boot when the twin first reaches them, so
    # it meets them at boot at every speedup (when they booted at launch, a twin 0.3 s of wall
    # late met them 6 s into their boot at 20x, and its bring-up was 40 % lighter than at 5x);
    # what is left is where the arming retries fall around the pre-arm checks
    up = {s: r["phases"]["bring_up"]["traffic_bytes"] for s, r in runs.items()}
    assert max(up.values()) <= 1.10 * min(up.values()), up
