"""A fence: the twin sets each autopilot's own (a circle about home and a ceiling, by the
autopilot's parameters) at bring-up and reads it back; the simulator enforces it as the
autopilots do (breach: said, then RTL, land or hold); and no set-point the twin sends would
take a vehicle out of it."""

import math

import numpy as np
import pytest
from conftest import quick_vehicle as Vehicle
from sim_in_thread import ThreadFleet
from test_px4_session import fly
from test_session import run
from test_twin_link import TWIN_STREAMS
from test_vehicle_core import S, cmd, fly_ready, from_gcs

from mavtwin.link import session as session_mod
from mavtwin.link.session import Phase, SessionConfig, VehicleSession
from mavtwin.model.scenario import load
from mavtwin.twin.fence import MARGIN_M, fence_for, guard
from mavtwin.twin.fleet import PhysicalFleet
from mavtwin.twin.launch import free_udp_range
from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.modes import PX4
from sim_vehicles.wire.dialect import mavlink as m


def _velocity(v, now, vn, ve, seconds):
    """Fly a velocity set-point, refreshed every 0.5 s (the GUIDED timeout is 3 s); every message."""
    out = []
    for k in range(int(seconds * 2)):
        t = now + k * S // 2
        v.receive(from_gcs(m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0,
                                                                            vn, ve, 0, 0, 0, 0, 0, 0)), t)
        out += v.tick(t)
    return out


@pytest.mark.parametrize("action, mode", [(1, "RTL"), (2, "LAND"), (0, "GUIDED")])
def test_a_breach_of_the_circle_is_said_then_acted_on_as_fence_action_says(action, mode):
    v = Vehicle(1, params={"FENCE_ENABLE": 1, "FENCE_RADIUS": 40, "FENCE_ACTION": action})
    now = fly_ready(v) + 12 * S
    out = _velocity(v, now, 8.0, 0.0, 10)
    texts = [o for o in out if o.get_type() == "STATUSTEXT" and "Fence Breach: circle" in o.text]
    assert len(texts) == 1 and texts[0].severity == m.MAV_SEVERITY_WARNING  # said once
    assert v.autopilot.mode.name == mode
    sys_status = [o for o in out if o.get_type() == "SYS_STATUS"]
    assert not sys_status or all(o.onboard_control_sensors_enabled & m.MAV_SYS_STATUS_GEOFENCE for o in sys_status)


def test_the_ceiling_and_px4s_geofence():
    v = Vehicle(1, params={"FENCE_ENABLE": 1, "FENCE_ALT_MAX": 10})
    now = fly_ready(v) + 12 * S
    cmd(v, now, m.MAV_CMD_DO_SET_MODE, 1, 4)
    v.receive(from_gcs(m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DF8, 0, 0, -14,
                                                                        0, 0, 0, 0, 0, 0, 0, 0)), now)
    out = v.tick(now + 20 * S)
    assert any(o.get_type() == "STATUSTEXT" and "Fence Breach: altitude" in o.text for o in out)
    assert v.autopilot.mode.name == "RTL"
    px4 = Vehicle(1, flavour=PX4, params={"GF_MAX_HOR_DIST": 40, "GF_ACTION": 3})
    s = VehicleSession()
    for _ in range(100):  # the twin's own bring-up: OFFBOARD, hovering, the set-point streamed as PX4 needs
        s.resend_setpoint()
        run(s, px4, 0.25)
    assert s.phase is Phase.READY
    for _ in range(40):  # north at 8 m/s, the set-point streamed as PX4 needs
        s.send_velocity(8.0, 0.0)
        run(s, px4, 0.25)
    assert px4.autopilot.mode.name == "AUTO.RTL" and "Geofence violated" in s.mirror.last_text


@pytest.mark.parametrize("flavour, names", [(None, ("FENCE_RADIUS", "FENCE_ALT_MAX", "FENCE_TYPE", "FENCE_ACTION", "FENCE_ENABLE")),
                                            (PX4, ("GF_MAX_HOR_DIST", "GF_MAX_VER_DIST", "GF_ACTION"))])
def test_bring_up_sets_the_autopilots_own_fence_and_reads_it_back(flavour, names):
    v = Vehicle(1, **({"flavour": flavour} if flavour else {}))
    s = VehicleSession(SessionConfig(fence=(120.0, 15.0)))
    fly(s, v, 25)  # the set-point streamed between pieces, as PX4 needs
    assert s.phase is Phase.READY and tuple(s.fence.read_back()) == names
    radius, ceiling = (v.params[n] for n in names[:2])
    assert (radius, ceiling) == (120.0, 15.0)
    assert v.params["GF_ACTION"] == 3 if flavour else v.params["FENCE_ENABLE"] == 1  # PX4's integer set in its own type


def test_a_fence_refused_or_missing_stops_the_bring_up_with_one_line(monkeypatch):
    v = Vehicle(1)
    s = VehicleSession(SessionConfig(fence=(20.0, 15.0)), name="uav0")  # ArduCopter's smallest radius is 30 m
    run(s, v, 10)
    assert s.phase is Phase.FAILED and "kept FENCE_RADIUS at 150 where 20 was set (refused)" in s.error
    assert not v.autopilot.armed  # never armed, never flown
    monkeypatch.setattr(session_mod, "fence_params", lambda control, r, c: (("FENCE_NONE", r, m.MAV_PARAM_TYPE_REAL32),))
    v2, s2 = Vehicle(1), VehicleSession(SessionConfig(fence=(120.0, 15.0)), name="uav1")
    run(s2, v2, 20)
    assert s2.phase is Phase.FAILED and "no answer to PARAM_SET FENCE_NONE after 10 tries" in s2.error


def test_the_scenarios_fence_covers_the_area_from_the_hangar():
    sc = load("paper")  # 200 x 200 m, the hangar at a corner, 5 m up
    radius, ceiling = fence_for(sc)
    assert radius == pytest.approx(math.hypot(200, 200) + MARGIN_M) and ceiling == 15.0


def test_no_guarded_set_point_ends_a_slot_outside_the_fence():
    rng = np.random.default_rng(7)
    radius, tau = 100.0, 1.0
    for _ in range(5000):
        ned = tuple(rng.uniform(-110, 110, 2)) + (-5.0,)
        v = tuple(rng.uniform(-15, 15, 2)) + (0.0,)
        (vn, ve, vd), scaled = guard(ned, v, tau, radius, margin_m=20.0)
        end = math.hypot(ned[0] + vn * tau, ned[1] + ve * tau)
        assert end <= max(80.0, math.hypot(ned[0], ned[1])) + 1e-6  # inside, or (past the edge) no farther out
        assert scaled == (math.hypot(ned[0] + v[0] * tau, ned[1] + v[1] * tau) > 80.0) and vd == 0.0


def test_over_mavlink_the_twin_flies_its_vehicles_into_their_fence_and_never_through_it():
    base = free_udp_range(1)
    sim = ThreadFleet(FleetConfig(count=1, base_port=base, lockstep=True, params=tuple({"SIM_PREARM_S": 1.0,
                                                                                        "SIM_EKF_ORIGIN_S": 0.5,
                                                                                        "SIM_LOCAL_POS_S": 0.5}.items())))
    fleet = PhysicalFleet([f"udpout:127.0.0.1:{base}"], f"udpout:127.0.0.1:{base - 1}",
                          SessionConfig(takeoff_alt_m=5.0, streams_hz=TWIN_STREAMS, fence=(60.0, 15.0)), tau_s=1.0)
    try:
        fleet.bring_up(timeout_s=30)
        vehicle = sim.vehicle(0)
        assert vehicle.params["FENCE_ENABLE"] == 1 and vehicle.params["FENCE_RADIUS"] == 60.0
        for _ in range(15):  # 8 m/s east for 15 slots: 120 m, twice the fence's radius
            fleet.step([(0.0, 8.0, 0.0)])
        assert fleet.fence_guarded > 0 and vehicle.autopilot.fence_breach is None
        # the guard aims each slot's end inside the fence less its margin; the response's overshoot stays in the margin
        assert vehicle.autopilot.mode.name == "GUIDED" and 60.0 - MARGIN_M < math.hypot(vehicle.state.x, vehicle.state.y) < 60.0
    finally:
        fleet.close(land=False)
        sim.close()


def test_px4_sends_an_integer_parameters_bytes_and_refuses_one_set_in_another_type():
    from sim_vehicles.wire.param_encoding import decode, encode

    i32, real = m.MAV_PARAM_TYPE_INT32, m.MAV_PARAM_TYPE_REAL32
    assert decode(encode(3, i32, True), i32, True) == 3 and encode(3, i32, True) < 1e-40 and encode(3, i32, False) == 3.0
    assert decode(2.5, real, True) == 2.5
    v = Vehicle(1, flavour=PX4)
    cmd(v, S, m.MAV_CMD_DO_SET_MODE, 1, 0)  # (any first frame opens the link)
    v.receive(from_gcs(m.MAVLink_param_request_read_message(1, 1, b"GF_ACTION", -1)), S)
    (pv,) = [o for o in v.tick(S) if o.get_type() == "PARAM_VALUE"]
    assert pv.param_type == i32 and decode(pv.param_value, i32, True) == 2 and pv.param_value != 2.0
    v.receive(from_gcs(m.MAVLink_param_set_message(1, 1, b"GF_ACTION", 3.0, real)), S)  # a cast float, the wrong type
    out = v.tick(S)
    # as PX4 SITL does (measured: a REAL32 4.0 for GF_ACTION got no echo and left it as it was)
    assert v.params["GF_ACTION"] == 2 and not [o for o in out if o.get_type() in ("PARAM_VALUE", "STATUSTEXT")]
    assert v.ignored["param_set:type_mismatch"] == 1
