"""The session flies a PX4 vehicle (sans-IO, in memory): picked from the heartbeat, arm ->
takeoff in AMSL -> climb -> set-point stream -> OFFBOARD, unasked streams switched off."""

import math

import pytest
from conftest import quick_vehicle
from test_session import run

from mavtwin.link.autopilots import ARDUPILOT, PX4, for_autopilot, setpoint_period_s, takeoff_params
from mavtwin.link.session import Phase, VehicleSession
from mavtwin.link.vehicle_clock import VehicleClock
from sim_vehicles import response
from sim_vehicles.modes import PX4 as PX4_FLAVOUR
from sim_vehicles.wire.dialect import Px4Mode
from sim_vehicles.wire.dialect import mavlink as m


def fly(session, vehicle, seconds, streamed=True):
    """``run`` in 0.25 s pieces, resending the set-point between them as the fleet does."""
    t = 0.0
    phases = []
    while t < seconds:
        run(session, vehicle, 0.25)
        if streamed:
            session.resend_setpoint()
        t += 0.25
        if not phases or phases[-1] != session.status:
            phases.append(session.status)
    return phases


def test_the_session_flies_px4_in_offboard():
    # PX4's first heartbeat comes 2.76 s after boot: checks that pass at 4 s keep it arming a while
    s, v = VehicleSession(), quick_vehicle(2, flavour=PX4_FLAVOUR, params={"SIM_PREARM_S": 4.0})
    phases = fly(s, v, 20)
    assert s.control is PX4 and s.ready
    # PX4's order: no mode switch before arming; OFFBOARD last, named in the status
    assert phases.index("arming") < phases.index("climbing") < phases.index("switching to OFFBOARD") < phases.index("ready")
    assert s.mirror.mode == Px4Mode.OFFBOARD and v.autopilot.mode.name == "OFFBOARD"
    assert -v.state.z == pytest.approx(5.0, abs=0.25)  # param7 was AMSL: home + 5 m
    assert s.mirror.home_alt_m == pytest.approx(v.home.alt_m, abs=0.01)
    assert s.setpoint_period == pytest.approx(0.125)  # a quarter of COM_OF_LOSS_T (PX4 SITL's 0.5 s), read from the vehicle
    quiet = s.traffic.by_type_in["HIGHRES_IMU"]
    fly(s, v, 5)
    assert s.traffic.by_type_in["HIGHRES_IMU"] == quiet  # switched off: the twin does not read it
    assert s.traffic.by_type_in["LOCAL_POSITION_NED"] > 0 and "SYS_STATUS" in s.mirror.seen
    s.send_velocity(2.0, 0.0)
    fly(s, v, 3)
    # followed as PX4's velocity loop follows it from a hover (SIH's drag and the PI loop: 1.6 m/s at 3 s)
    _, (vx, _, _), *_ = response.advance((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 0.0, 0.0),
                                         response.for_flavour(v.params, True), 3.0)
    assert v.autopilot.mode.name == "OFFBOARD" and v.state.vx == pytest.approx(vx, abs=0.05) and vx > 1.2


def test_without_the_stream_px4_leaves_offboard_and_the_session_says_so():
    s, v = VehicleSession(), quick_vehicle(2, flavour=PX4_FLAVOUR)
    fly(s, v, 20)
    s.send_velocity(2.0, 0.0)
    fly(s, v, 3, streamed=False)  # one set-point per slot is not enough for PX4
    assert v.autopilot.mode.name == "AUTO.LOITER" and s.mirror.mode == Px4Mode.AUTO_LOITER
    assert "offboard control lost" in s.mirror.last_text


def test_the_loss_timeout_sets_the_stream_period():
    s, v = VehicleSession(), quick_vehicle(1, flavour=PX4_FLAVOUR, params={"COM_OF_LOSS_T": 0.4})
    fly(s, v, 4)  # (PX4's MAVLink is heard from 2.76 s after boot)
    assert s.setpoint_period == pytest.approx(0.1)
    assert setpoint_period_s(float("nan"), 0.25) == 0.25 and setpoint_period_s(10.0, 0.25) == 0.25
    assert VehicleSession().setpoint_period is None  # ArduPilot (the default): one per slot


def test_dialect_from_the_heartbeat():
    assert for_autopilot(m.MAV_AUTOPILOT_PX4) is PX4
    assert for_autopilot(m.MAV_AUTOPILOT_ARDUPILOTMEGA) is ARDUPILOT and for_autopilot(None) is ARDUPILOT
    px4, ap = takeoff_params(PX4, 5.0, 584.0), takeoff_params(ARDUPILOT, 5.0, 584.0)
    assert px4[6] == 589.0 and all(math.isnan(x) for x in (px4[3], px4[4], px4[5]))  # AMSL, and "here"
    assert ap == (0, 0, 0, 0, 0, 0, 5.0)
    assert PX4.set_mode_params == (m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
    assert Phase.MODE.value == "switching to the guided mode"


def test_vehicle_clock_leads_at_the_measured_speedup():
    c = VehicleClock(0.0)
    assert c.rate == 1.0
    for k in range(11):  # a 20x vehicle: 1 s of its time every 50 ms
        c.heard(k * 0.05, 1000 * k)
    assert c.rate == pytest.approx(20.0)
    assert c.lead(0.525) == pytest.approx(10.5)  # 25 ms after the last sample: half a vehicle second
    assert c.now(0.525) == pytest.approx(10.025)  # the loss clock still runs at the wall's pace
    c.heard(0.6, 100)  # it restarted
    assert c.rate == 1.0


def _battery_msg(energy_hj, current_ca, mv=16000, remaining=90):
    cells = [mv] + [65535] * 9
    return m.MAVLink_battery_status_message(0, 0, 0, 32767, cells, current_ca, -1, energy_hj, remaining)


def test_energy_from_the_counter_else_volts_times_amps_else_estimated():
    from mavtwin.link.mirror import Mirror
    from mavtwin.link.mirror import battery as _battery

    counter = Mirror()
    counter.voltage_v = 16.0
    _battery(counter, _battery_msg(50, 2000))
    assert counter.energy_j == 5000.0 and counter.energy0_j == 5000.0  # the vehicle's own counter wins
    vi = Mirror()  # PX4 with a power module: energy_consumed -1, current known
    for t_ms in (1000, 2000, 4000):
        vi.time_boot_ms, vi.voltage_v = t_ms, 16.0
        _battery(vi, _battery_msg(-1, 2000))  # 16 V x 20 A = 320 W
    assert vi.energy0_j == 0.0 and vi.energy_j == pytest.approx(320.0 * 3)
    assert counter.energy_source == "counter" and vi.energy_source == "current" and not vi.energy_estimated
    from mavtwin.link.mirror import update_mirror
    from sim_vehicles.wire.dialect import mavlink as m

    sih = Mirror()  # PX4 SITL's SIH: no counter, no current, BAT1_CAPACITY unset: the power model
    sih.voltage_v, sih.armed = 16.2, True
    _battery(sih, _battery_msg(-1, -1))
    assert sih.energy0_j == 0.0 and sih.energy_source == "model" and sih.energy_estimated
    update_mirror(sih, m.MAVLink_local_position_ned_message(1000, 0, 0, -5, 4.0, 0, -1.0), 0.0)  # the model's clock starts
    update_mirror(sih, m.MAVLink_local_position_ned_message(3000, 0, 0, -5, 0, 0, 0), 0.0)  # 2 s at the last sample's motion
    pm = sih.power_model  # ArduCopter SITL's quad, fitted: and braking the 1 m/s climb to 0 spends less
    flown = 2 * (pm.hover_w + pm.drag_w_per_ms2 * 16 + pm.climb_w_per_ms * 1.0) - pm.accel_w_per_ms2 * 1.0
    assert pm.hover_w == 355.2 and sih.energy_j == pytest.approx(flown)
    sih.armed = False
    update_mirror(sih, m.MAVLink_local_position_ned_message(4000, 0, 0, 0, 0, 0, 0), 0.0)
    assert sih.energy_j == pytest.approx(flown)  # disarmed: idle, 0 W
    pct = Mirror()  # the capacity is set: the remaining percentage, at the pack's voltage
    pct.voltage_v, pct.capacity_mah = 16.0, 5000.0
    _battery(pct, _battery_msg(-1, -1, remaining=90))
    _battery(pct, _battery_msg(-1, -1, remaining=88))
    assert pct.energy_source == "percentage" and pct.energy_j == pytest.approx(0.02 * 5000 * 3.6 * 16.0)


def test_setpoint_stream_timing():
    from mavtwin.twin.setpoint_stream import SetpointStream

    st = SetpointStream(3)
    periods = [0.25, None, 0.1]
    assert st.due(periods, [0.0, 0.0, 0.0]) == [0, 2]  # never sent: due at once; ArduPilot (None) never
    st.due(periods, [1.0, 1.0, 1.0], fresh=True)  # new set-points went out at 1.0
    assert st.due(periods, [1.2, 1.2, 1.05]) == []
    assert st.due(periods, [1.25, 1.25, 1.1]) == [0, 2]
    st.resent(0, 1.25)
    assert st.due(periods, [1.4, 9.0, 1.1]) == [2]
    assert SetpointStream.wall_wait(periods, [20.0, 1.0, 1.0]) == pytest.approx(0.00625)  # 0.25 s of a 20x vehicle
    assert SetpointStream.wall_wait([None], [1.0]) == 0.05


def test_a_long_text_in_chunks_is_read_whole():
    """PX4 sends "Arming denied: Resolve system health failures first" in two chunks of one id:
    the mirror (and so a bring-up's error) quotes it whole, not its last chunk."""
    from mavtwin.link.mirror import Mirror, update_mirror
    from sim_vehicles.wire.dialect import mavlink as m

    mir = Mirror()
    for seq, part in enumerate((b"Arming denied: Resolve system health failures firs", b"t\t")):
        update_mirror(mir, m.MAVLink_statustext_message(m.MAV_SEVERITY_WARNING, part, 7, seq), 0.0)
    assert mir.last_text == "Arming denied: Resolve system health failures first"
    update_mirror(mir, m.MAVLink_statustext_message(m.MAV_SEVERITY_WARNING, b"Takeoff denied"), 0.0)
    assert mir.last_text == "Takeoff denied"  # a new text replaces it
