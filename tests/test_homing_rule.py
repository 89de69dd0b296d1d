"""Homing ends on a rule that a centimetre cannot move by a whole slot: position samples come
``HOMING_SAMPLES`` times a slot while homing (worst case on this overshoot: 0.75 s). Checked on an overshoot like ArduCopter SITL's
(it passes over home, peaks about the 0.5 m tolerance a slot later, and comes back), and on
the simulator's fleet over UDP, which asks for the faster stream for the approach and
restores it after."""

import math

import numpy as np

from mavtwin.model.scenario import load
from mavtwin.twin.homing import HOME_SPEED_MPS, HOME_TOL_M, HOMING_SAMPLES, NEAR_SLOTS, at_home
from mavtwin.twin.physical import PhysicalUAVs

TOL = HOME_TOL_M
OLD_TOL = 0.5  # the tolerance that sat on ArduCopter's overshoot


def _overshoot(peak_m: float, t: float) -> tuple[float, float]:
    """Distance past home and speed: in at 1 m/s, over home at 7 s, out to ``peak_m`` at 8 s, back."""
    if t < 7.0:
        return 7.0 - t, -1.0
    u = t - 7.0
    return peak_m * u * math.exp(1.0 - u), peak_m * (1.0 - u) * math.exp(1.0 - u)


def _end_s(peak_m: float, per_slot: int, tol: float = TOL) -> float:
    for k in range(1, 40 * per_slot):
        t = k / per_slot
        x, v = _overshoot(peak_m, t)
        if at_home((x, 0.0, 0.0), (v, 0.0, 0.0), tol):
            return t
    raise AssertionError("never home")


def test_a_tolerance_on_the_overshoot_flips_by_a_whole_slot_on_a_centimetre_and_the_homing_rule_does_not():
    assert _end_s(0.495, 1, OLD_TOL) == 8.0 and _end_s(0.505, 1, OLD_TOL) == 9.0  # the knife edge: ArduCopter's 0.49-0.52 m
    assert HOMING_SAMPLES >= 4 and HOME_SPEED_MPS == 0.3 and HOME_TOL_M == 1.0
    # the old tolerance at four samples a slot: where the peak sits on it the vehicle lingers
    # within a centimetre of it for about 0.4 s, so the end still moves by that and a sample
    old = [abs(_end_s(p - 0.005, HOMING_SAMPLES, OLD_TOL) - _end_s(p + 0.005, HOMING_SAMPLES, OLD_TOL)) for p in np.linspace(0.2, 0.8, 601)]
    assert 0.25 <= max(old) < 1.0, max(old)
    # the rule: a tolerance above any overshoot of this size ends at its turn (below the speed),
    # which a centimetre of overshoot moves by one sample at most, and mostly not at all
    flips = [abs(_end_s(p - 0.005, HOMING_SAMPLES) - _end_s(p + 0.005, HOMING_SAMPLES)) for p in np.linspace(0.2, 0.8, 601)]
    assert max(flips) <= 1.0 / HOMING_SAMPLES and np.mean(np.array(flips) > 0) < 0.05, (max(flips), np.mean(np.array(flips) > 0))


def test_homing_asks_for_the_faster_stream_and_restores_one_sample_a_slot():
    u = PhysicalUAVs(load("paper"), 1, 1, say=lambda line: None)
    try:
        u.home()
        for t in range(6):
            u.fly(u.xy() + np.array([8.0, 0.0]))
        s = u.fleet.sessions[0]
        before, t_before = s.traffic.by_type_in["LOCAL_POSITION_NED"], u.fleet.clock.time_ms
        u.home()
        during = s.traffic.by_type_in["LOCAL_POSITION_NED"] - before
        slots = (u.fleet.clock.time_ms - t_before) / 1000
        assert abs(math.hypot(*s.mirror.ned[:2])) < TOL
        t0 = s.mirror.position_ms
        u.fly(u.xy())
        # one sample a slot again, on the slot's end (lockstep: the clock's time after the advance)
        assert s.mirror.position_ms == u.fleet.clock.time_ms and s.mirror.position_ms - t0 == 1000
        phases = u.measured()["phases"]
        assert phases["homing"]["traffic_bytes"] > 0
        # 48 m out at up to 10 m/s: the way in at one sample a slot, the last two slots' approach at four
        assert slots + HOMING_SAMPLES <= during <= slots + HOMING_SAMPLES * (NEAR_SLOTS + 2), (during, slots)
    finally:
        u.close()
