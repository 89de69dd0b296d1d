"""The pilot's flight-mode switch: RC_CHANNELS_OVERRIDE on FLTMODE_CH moves the mode as
ArduCopter's switch does (its PWM bands, a 200 ms debounce, only a change of position acts),
from any station, whoever armed the vehicle."""

import pytest
from conftest import quick_vehicle as Vehicle
from test_vehicle_core import GCS, S, cmd, fly_ready

from sim_vehicles.modes import PX4
from sim_vehicles.rc_switch import ModeSwitch, position
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import CopterMode
from sim_vehicles.wire.dialect import mavlink as m

PILOT = FrameCodec(77, 190)  # another station than the one that armed it


@pytest.mark.parametrize("pwm, pos", [(901, 1), (1230, 1), (1231, 2), (1360, 2), (1361, 3), (1490, 3), (1491, 4),
                                      (1620, 4), (1621, 5), (1749, 5), (1750, 6), (2199, 6), (900, None), (2200, None)])
def test_a_pulse_falls_in_arducopters_bands(pwm, pos):
    assert position(pwm) == pos


def _switch(v, now, pwm, ch=5, codec=PILOT):
    chans = [65535] * 8
    chans[ch - 1] = pwm
    (msg,) = codec.decode(codec.encode(m.MAVLink_rc_channels_override_message(1, 1, *chans)))
    v.receive(msg, now)
    return v.tick(now)


def _mode(v):
    return v.autopilot.mode.custom_mode


def test_another_station_takes_the_vehicle_with_the_switch_and_hands_it_back():
    v = Vehicle(1, params={"FLTMODE3": CopterMode.LOITER, "FLTMODE6": CopterMode.GUIDED})
    now = fly_ready(v) + 12 * S
    v.tick(now)
    assert _mode(v) == CopterMode.GUIDED and not v.autopilot.landed
    _switch(v, now, 1400)  # position 3
    v.tick(now + 150_000)
    assert _mode(v) == CopterMode.GUIDED  # the debounce: not yet
    out = v.tick(now + 200_000)
    assert _mode(v) == CopterMode.LOITER
    assert any(o.get_type() == "HEARTBEAT" and o.custom_mode == CopterMode.LOITER for o in out)  # said at once
    # the station that armed it may still change the mode while the switch is held: only a change of position acts
    assert cmd(v, now + S, m.MAV_CMD_DO_SET_MODE, 1, CopterMode.GUIDED)[0].result == m.MAV_RESULT_ACCEPTED
    _switch(v, now + 3 * S // 2, 1400)  # refreshed, same position
    v.tick(now + 2 * S)
    assert _mode(v) == CopterMode.GUIDED
    _switch(v, now + 2 * S, 1400 + 1000)  # no pulse (2400 us): ignored
    _switch(v, now + 3 * S, 1900)  # position 6: handed back to GUIDED by the pilot
    v.tick(now + 3 * S + 300_000)
    assert _mode(v) == CopterMode.GUIDED
    _switch(v, now + 4 * S, 1400)
    v.tick(now + 4 * S + 300_000)
    assert _mode(v) == CopterMode.LOITER


def test_a_lapsed_or_released_override_leaves_the_mode_and_a_bad_mode_is_said():
    v = Vehicle(1, params={"FLTMODE2": CopterMode.LOITER, "FLTMODE4": 30, "RC_OVERRIDE_TIME": 0.1})
    now = fly_ready(v) + 12 * S
    _switch(v, now, 1300)  # held 0.1 s only: the debounce never completes
    v.tick(now + S)
    assert _mode(v) == CopterMode.GUIDED and v.mode_switch.held is None
    v.params.set("RC_OVERRIDE_TIME", 3)
    _switch(v, now + S, 1300)
    v.tick(now + S + 300_000)
    assert _mode(v) == CopterMode.LOITER
    _switch(v, now + 2 * S, 0)  # released: no radio behind it, the mode stays
    v.tick(now + 3 * S)
    assert _mode(v) == CopterMode.LOITER
    _switch(v, now + 3 * S, 1550)  # position 4: FLTMODE4 names no mode of this vehicle
    out = v.tick(now + 3 * S + 300_000)
    assert _mode(v) == CopterMode.LOITER
    assert any(o.get_type() == "STATUSTEXT" and "Flight mode change failed" in o.text for o in out)


def test_the_mode_channel_is_fltmode_ch_and_the_px4_flavour_reads_no_switch():
    v = Vehicle(1, params={"FLTMODE_CH": 8, "FLTMODE3": CopterMode.LOITER})
    now = fly_ready(v) + 12 * S
    _switch(v, now, 1400, ch=5)
    v.tick(now + S)
    assert _mode(v) == CopterMode.GUIDED  # channel 5 is not the mode channel now
    _switch(v, now + S, 1400, ch=8, codec=GCS)
    v.tick(now + S + 300_000)
    assert _mode(v) == CopterMode.LOITER
    px4 = Vehicle(1, flavour=PX4)
    _switch(px4, S, 1400)
    assert px4.ignored["rc_override:no_mode_channel"] == 1


def test_the_switch_state_wakes_the_vehicle_when_its_debounce_ends():
    sw = ModeSwitch()
    sw.override(1400, 1_000_000, 3.0)
    assert sw.next_event_us() == 1_200_000 and sw.due(1_100_000) is None and sw.due(1_200_000) == 3
    assert sw.due(1_300_000) is None and sw.next_event_us() == 4_000_000  # once; then the lapse
