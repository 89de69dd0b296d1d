"""Pure physics: exact bounded-acceleration motion and the battery model."""

import math

import pytest

from sim_vehicles import battery as bat
from sim_vehicles import kinematics as kin


def integrate_small_steps(s, vt, limits, dt, h=1e-4):
    for _ in range(int(round(dt / h))):
        s = kin.step(s, vt, limits, h)
    return s


@pytest.mark.parametrize("dt", [0.05, 0.4, 1.0, 3.7])
def test_step_is_exact_for_any_dt(dt):
    lim = kin.Limits(accel_xy=5.0, accel_z=3.0)
    s0 = kin.State(z=-5.0, vx=1.0, vy=-2.0)
    vt = (8.0, 0.0, -1.0)
    one = kin.step(s0, vt, lim, dt)
    many = integrate_small_steps(s0, vt, lim, dt)
    for a, b in zip((one.x, one.y, one.z, one.vx, one.vy, one.vz), (many.x, many.y, many.z, many.vx, many.vy, many.vz)):
        assert a == pytest.approx(b, abs=2e-3)


def test_acceleration_is_bounded_and_target_reached():
    lim = kin.Limits(accel_xy=4.0, accel_z=2.0)
    s = kin.step(kin.State(), (8.0, 0.0, 0.0), lim, 1.0)
    assert s.vx == pytest.approx(4.0)  # 1 s at 4 m/s^2
    assert s.x == pytest.approx(2.0)
    s = kin.step(s, (8.0, 0.0, 0.0), lim, 10.0)
    assert s.vx == 8.0
    # accelerates for 1 more second (covering 6 m), then 9 s at 8 m/s
    assert s.x == pytest.approx(2.0 + 6.0 + 72.0)


def test_ground_is_a_floor():
    s = kin.step(kin.State(z=-0.1, vz=2.0), (0.0, 0.0, 2.0), kin.Limits(), 1.0)
    assert s.z == 0.0 and s.vz <= 0.0


def test_clip_xy_keeps_direction():
    vx, vy = kin.clip_xy(30.0, 40.0, 10.0)
    assert math.hypot(vx, vy) == pytest.approx(10.0)
    assert vy / vx == pytest.approx(40 / 30)
    assert kin.clip_xy(1.0, 1.0, 10.0) == (1.0, 1.0)


def test_battery_drains_with_power_and_speed():
    p = bat.BatteryParams(capacity_mah=5000, cells=4, hover_w=180.0)
    hover = bat.power_w(p, True, 0.0, 0.0)
    fast = bat.power_w(p, True, 10.0, 0.0)
    climb = bat.power_w(p, True, 0.0, 2.0)
    assert hover == 180.0 and fast > hover and climb > hover
    assert bat.power_w(p, False, 0.0, 0.0) == p.idle_w
    # ArduCopter 4.5.2 SITL's quad (the defaults, fitted): 355 W hovering, 368 W at 8 m/s, 32 A (403 W)
    # climbing at 1.2 m/s while accelerating up at 0.9 m/s/s, as its takeoff does
    q = bat.BatteryParams()
    assert bat.power_w(q, True, 0.0, 0.0) == 355.2 and bat.power_w(q, True, 8.0, 0.0) == pytest.approx(367.9, abs=0.1)
    assert bat.power_w(q, True, 0.0, 1.2, 0.9) == pytest.approx(403, abs=3)
    # a takeoff's spool-up: the share of hover power, exact over any step
    assert bat.spool_share(0, 1, 2, 3) == 0 and bat.spool_share(3, 4, 2, 3) == 1 and bat.spool_share(2, 3, 2, 3) == 0.5
    assert bat.spool_share(1.5, 3.5, 2, 3) == pytest.approx((0.5 + 0.5) / 2)
    assert bat.voltage_v(q, bat.BatteryState()) == pytest.approx(12.6)
    b = bat.drain(p, bat.BatteryState(), hover, 60.0)
    assert b.energy_j == pytest.approx(180.0 * 60.0)
    # charge = P/V * t: at 16.8 V, 180 W for 60 s is 178.6 mAh
    assert b.charge_mah == pytest.approx(180.0 / 16.8 * 60 / 3.6, rel=1e-6)
    assert bat.voltage_v(p, b) < bat.voltage_v(p, bat.BatteryState())
    assert bat.remaining_fraction(p, bat.BatteryState(charge_mah=6000)) == 0.0


def test_the_inlined_horizontal_shaper_is_the_shapers_own_step_to_the_bit():
    import random

    from sim_vehicles import response

    r = response.Response(accel_xy=2.554, jerk_xy=20.0, lag_s=0.3385)
    rng = random.Random(7)
    h = 0.02
    for _ in range(5000):  # commands near and far from their target, accelerating or not
        cv = (rng.uniform(-12, 12), rng.uniform(-12, 12))
        ca = rng.choice([(0.0, 0.0), (rng.uniform(-3, 3), rng.uniform(-3, 3))])
        t = rng.choice([cv, (cv[0] + rng.uniform(-0.01, 0.01), cv[1]), (rng.uniform(-12, 12), rng.uniform(-12, 12))])
        _, _, c, a, _, _ = response.advance((0.0, 0.0, -30.0), (*cv, 0.0), (*cv, 0.0), (*ca, 0.0), (*t, 0.0), r, h)
        want_c, want_a = response._shape_xy(cv, ca, t, r.accel_xy, r.jerk_xy, h)
        assert (c[:2], a[:2]) == (want_c, want_a)
