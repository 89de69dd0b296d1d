"""The simulator's pack empties as a real one does (the voltage falls past its capacity), its
battery failsafes act as ArduCopter's and PX4's do by their own parameters, and a pack is
swapped on the ground with MAV_CMD_BATTERY_RESET."""

import pytest
from conftest import quick_vehicle as Vehicle
from test_px4_session import fly
from test_vehicle_core import S, cmd, fly_ready

from mavtwin.link.session import VehicleSession
from sim_vehicles import battery as bat
from sim_vehicles.modes import PX4
from sim_vehicles.wire.dialect import mavlink as m


def _texts(out, part):
    return [o for o in out if o.get_type() == "STATUSTEXT" and part in o.text]


def _hover(v, start, seconds):
    out = []
    for k in range(1, seconds + 1):
        out += v.tick(start + k * S)
    return out


def test_a_low_then_a_critical_pack_returns_then_lands_as_the_failsafe_parameters_say():
    # 200 mAh at 28 A hovering: low once 100 mAh are used (about 13 s), critical past 120 (while RTL still climbs)
    v = Vehicle(1, params={"BATT_CAPACITY": 200, "BATT_LOW_MAH": 100, "BATT_FS_LOW_ACT": 2, "BATT_CRT_MAH": 80,
                           "BATT_FS_CRT_ACT": 1})
    now = fly_ready(v)
    out = _hover(v, now, 10)
    assert not _texts(out, "Battery") and v.autopilot.mode.name == "GUIDED"
    modes = []
    for k in range(1, 31):
        out = v.tick(now + (10 + k) * S)
        modes += [(t.text.split(" ")[3], v.autopilot.mode.name, t.severity) for t in _texts(out, "Battery 1 is")]
    assert [m_[0] for m_ in modes] == ["low", "critical"]  # each said once, in that order
    assert modes[0][1:] == ("RTL", m.MAV_SEVERITY_WARNING) and modes[1][1:] == ("LAND", m.MAV_SEVERITY_CRITICAL)


def test_past_its_capacity_the_voltage_falls_and_arducopters_default_only_warns():
    p = bat.BatteryParams(capacity_mah=3300, cells=3)
    assert bat.voltage_v(p, bat.BatteryState(0, 3300)) == pytest.approx(10.5)
    assert bat.voltage_v(p, bat.BatteryState(0, 3300 * 1.02)) == pytest.approx(9.9)
    assert bat.voltage_v(p, bat.BatteryState(0, 3300 * 1.5)) == pytest.approx(9.0)  # the floor
    v = Vehicle(1, params={"BATT_CAPACITY": 150})  # BATT_LOW_VOLT 10.5 V for BATT_LOW_TIMER 10 s, BATT_FS_LOW_ACT 0
    now = fly_ready(v)
    out = _hover(v, now, 40)
    assert len(_texts(out, "Battery 1 is low")) == 1 and v.autopilot.mode.name == "GUIDED"  # said, not acted on


def test_a_pack_is_swapped_only_on_the_ground_and_the_levels_start_again():
    v = Vehicle(1, params={"BATT_CAPACITY": 200, "BATT_LOW_MAH": 100})
    now = fly_ready(v)
    _hover(v, now, 20)
    assert v.battery_watch.level == 1
    ack, _ = cmd(v, now + 21 * S, m.MAV_CMD_BATTERY_RESET, 1, 100)
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED  # armed: not while flying
    cmd(v, now + 21 * S, m.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0)
    _hover(v, now + 21 * S, 40)
    assert not v.autopilot.armed
    energy = v.battery.energy_j
    ack, out = cmd(v, now + 62 * S, m.MAV_CMD_BATTERY_RESET, 1, 100)
    assert ack.result == m.MAV_RESULT_ACCEPTED and v.battery.charge_mah == 0 and v.battery_watch.level == 0
    assert v.battery.energy_j == energy  # the energy counter meters the flight, not the pack
    assert cmd(v, now + 63 * S, m.MAV_CMD_BATTERY_RESET, 1, 0)[0].result == m.MAV_RESULT_DENIED


def test_px4_returns_at_critical_and_lands_at_emergency():
    v = Vehicle(1, flavour=PX4, params={"BATT_CAPACITY": 250, "COM_LOW_BAT_ACT": 3})
    s = VehicleSession()
    fly(s, v, 20)  # the twin's bring-up: OFFBOARD, then hovering on its set-point stream
    assert v.autopilot.mode.name == "OFFBOARD"
    said = {}
    for _ in range(400):
        fly(s, v, 0.25)
        said.setdefault(s.mirror.last_text.split(" ")[0], v.autopilot.mode.name)  # the mode as each level was said
    assert said.get("Low") == "OFFBOARD"  # a warning only
    assert said.get("Critical") == "AUTO.RTL" and said.get("Emergency") == "AUTO.LAND"
