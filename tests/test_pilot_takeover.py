"""A pilot who takes over wins: once a vehicle leaves its guided mode by someone else's hand
(here a pilot's flight-mode switch, RC_CHANNELS_OVERRIDE from another station), the twin's
session sends it no set-point and no command that steers, says who holds it, and never
switches it back; it is the twin's again when it is back in the guided mode, or when the
operator hands it back. The session and the vehicle are both sans-IO, wired in memory."""

from conftest import quick_vehicle as Vehicle
from test_session import run

from mavtwin.link.mirror import Mirror, update_mirror
from mavtwin.link.session import Phase, VehicleSession
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import CopterMode
from sim_vehicles.wire.dialect import mavlink as m

PILOT = FrameCodec(77, 190)
SWITCH = {"FLTMODE3": CopterMode.LOITER, "FLTMODE6": CopterMode.GUIDED}


def _switch(v, pwm):
    chans = [65535] * 8
    chans[4] = pwm  # channel 5: ArduCopter's FLTMODE_CH
    (msg,) = PILOT.decode(PILOT.encode(m.MAVLink_rc_channels_override_message(1, 1, *chans)))
    v.receive(msg, v.now_us)


def _taken():
    s, v = VehicleSession(name="uav0"), Vehicle(1, params=SWITCH)
    run(s, v, 15)
    assert s.phase is Phase.READY
    s.send_velocity(3.0, 0.0)
    _switch(v, 1400)  # position 3: LOITER
    run(s, v, 1)
    return s, v


def test_a_taken_vehicle_is_sent_nothing_that_steers_and_stays_where_the_pilot_put_it():
    s, v = _taken()
    assert s.phase is Phase.TAKEN and s.left_guided and s.taken_by == "LOITER"
    assert "taken: in LOITER" in s.status and "GUIDED" in s.status
    out = dict(s.traffic.by_type_out)
    s.send_velocity(5.0, 5.0)
    s.command(m.MAV_CMD_DO_SET_MODE, 1, CopterMode.GUIDED)
    assert not s.resend_setpoint()  # the set-point stream ends with the takeover (PX4 needs it: not here)
    run(s, v, 20)  # 20 s of the session's timers: heartbeats only
    sent = {k: n - out.get(k, 0) for k, n in s.traffic.by_type_out.items() if n != out.get(k, 0)}
    assert set(sent) == {"HEARTBEAT"} and s.withheld == 2
    assert v.autopilot.mode.name == "LOITER" and s.phase is Phase.TAKEN


def test_the_pilot_hands_it_back_by_putting_it_in_guided():
    s, v = _taken()
    _switch(v, 1900)  # position 6: GUIDED
    run(s, v, 1)
    assert s.phase is Phase.READY and not s.left_guided
    before = s.traffic.by_type_out["SET_POSITION_TARGET_LOCAL_NED"]
    s.send_velocity(1.0, 0.0)
    assert s.traffic.by_type_out["SET_POSITION_TARGET_LOCAL_NED"] == before + 1


def test_the_operators_word_brings_it_up_from_where_it_is():
    s, v = _taken()
    modes = s.sent[m.MAV_CMD_DO_SET_MODE]
    s.hand_back(v.now_us / 1e6)
    run(s, v, 15)
    assert s.sent[m.MAV_CMD_DO_SET_MODE] > modes and v.autopilot.mode.name == "GUIDED" and s.phase is Phase.READY
    assert not v.autopilot.landed  # brought up in the air, where the pilot left it


def test_a_vehicle_that_someone_else_flies_at_first_contact_is_not_taken_from_them():
    v = Vehicle(1, params=SWITCH)
    pilot = VehicleSession(name="pilot")
    run(pilot, v, 15)  # another station flew it up (GUIDED, armed, at 5 m)
    _switch(v, 1400)
    run(pilot, v, 1)
    assert v.autopilot.mode.name == "LOITER" and v.autopilot.armed
    twin = VehicleSession(name="uav0")
    run(twin, v, 10)
    assert twin.phase is Phase.TAKEN and twin.sent[m.MAV_CMD_DO_SET_MODE] == 0 and v.autopilot.mode.name == "LOITER"


def test_a_boot_clock_that_goes_back_is_a_restart():
    mir = Mirror()
    for t in (5000, 6000, 5500):  # a late datagram is not a restart
        update_mirror(mir, m.MAVLink_system_time_message(0, t), 0.0)
    assert not mir.rebooted
    update_mirror(mir, m.MAVLink_system_time_message(0, 300), 0.0)
    assert mir.rebooted


def test_hand_back_names_a_run_or_says_in_one_line_why_not(tmp_path):
    import subprocess
    import sys

    from mavtwin.run.dir import RunDir

    r = subprocess.run([sys.executable, "-m", "mavtwin", "hand-back", str(tmp_path / "nowhere")], capture_output=True, text=True)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and "holds no run" in r.stderr
    (tmp_path / "config.json").write_text("{}")
    rd = RunDir(tmp_path)
    assert not rd.take_hand_back()
    rd.hand_back()
    assert rd.take_hand_back() and not rd.take_hand_back()  # the word is taken once


def test_a_vehicle_handed_back_on_the_ground_is_brought_up_not_counted_ready():
    s, v = _taken()
    _switch(v, 1300)  # (position 2: STABILIZE by default) the pilot lands it...
    v.params.set("FLTMODE2", 9)  # ...in LAND
    _switch(v, 1200)
    _switch(v, 1300)
    run(s, v, 30)
    assert not v.autopilot.armed and s.phase is Phase.TAKEN
    _switch(v, 1900)  # then hands it back in GUIDED, disarmed on the ground
    run(s, v, 0.5)
    assert s.phase is not Phase.READY  # not ready on the ground: brought up again
    run(s, v, 15)
    assert s.phase is Phase.READY and v.autopilot.armed and -v.state.z > 4.5
