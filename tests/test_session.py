"""The sans-IO session wired to a sans-IO vehicle in memory: no sockets, exact control."""

import pytest
from conftest import quick_vehicle as Vehicle  # the quick boot: ArduCopter's is tested apart

from mavtwin.link.session import Phase, SessionConfig, VehicleSession
from sim_vehicles import commands
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m


def run(session, vehicle, seconds, dt=0.05, drop=None):
    """Advance both sides together; ``drop(i)`` may discard the vehicle's i-th frame."""
    vcodec = FrameCodec(vehicle.sysid, 1)
    t = vehicle.now_us / 1e6
    i = 0
    for _ in range(int(seconds / dt)):
        t += dt
        for buf in session.datagrams_to_send(t):
            for msg in vcodec.decode(buf):
                vehicle.receive(msg, int(t * 1e6))
        for msg in vehicle.tick(int(t * 1e6)):
            buf = vcodec.encode(msg)
            i += 1
            if drop is None or not drop(i):
                session.receive_datagram(buf, t)
    return t


def test_bring_up_and_mirror():
    s, v = VehicleSession(), Vehicle(3)
    run(s, v, 15)
    assert s.phase is Phase.READY and s.mirror.sysid == 3
    assert s.mirror.armed and s.mirror.mode == 4
    assert s.mirror.ned == pytest.approx((v.state.x, v.state.y, v.state.z), abs=0.1)
    assert s.mirror.energy_j > 0 and s.mirror.battery_pct <= 100
    assert s.arm_attempts >= 1


def test_stream_fallback_when_message_interval_unsupported(monkeypatch):
    monkeypatch.delitem(commands.HANDLERS, m.MAV_CMD_SET_MESSAGE_INTERVAL)
    s, v = VehicleSession(), Vehicle(1)
    run(s, v, 15)
    assert s.phase is Phase.READY
    assert s.traffic.by_type_out["REQUEST_DATA_STREAM"] > 0
    assert s.traffic.by_type_in["LOCAL_POSITION_NED"] > 0


def test_unknown_systems_counted_and_ignored():
    s, v = VehicleSession(SessionConfig(expect_sysid=1)), Vehicle(1)
    run(s, v, 3)
    intruder = FrameCodec(99, 1)
    before = s.mirror.ned
    fake = m.MAVLink_local_position_ned_message(5000, 1e3, 1e3, -50, 0, 0, 0)
    s.receive_datagram(intruder.encode(fake), 3.1)
    s.receive_datagram(intruder.encode(m.MAVLink_heartbeat_message(2, 3, 0, 0, 0, 3)), 3.1)
    assert s.traffic.unknown_system == 2 and s.mirror.ned == before and s.mirror.sysid == 1


def test_sequence_gaps_are_counted_as_loss():
    s, v = VehicleSession(), Vehicle(1)
    dropped = []

    def drop(i):
        if i > 50 and i % 7 == 0:
            dropped.append(i)
            return True
        return False

    run(s, v, 20, drop=drop)
    assert s.traffic.lost == len(dropped) > 10


def test_lost_after_three_silent_heartbeat_periods():
    s, v = VehicleSession(), Vehicle(1)
    t = run(s, v, 2)
    assert not s.lost(t + 2.9) and s.lost(t + 3.1)


def test_nan_velocity_refused_before_the_wire():
    s = VehicleSession()
    with pytest.raises(ValueError, match="finite"):
        s.send_velocity(float("nan"), 0.0)


def test_ready_means_at_altitude_and_no_longer_climbing():
    s, v = VehicleSession(), Vehicle(2)
    t, dt = 0.0, 0.05
    vcodec = FrameCodec(v.sysid, 1)
    while s.phase is not Phase.READY and t < 30:
        t += dt
        for buf in s.datagrams_to_send(t):
            for msg in vcodec.decode(buf):
                v.receive(msg, int(t * 1e6))
        for msg in v.tick(int(t * 1e6)):
            s.receive_datagram(vcodec.encode(msg), t)
    assert s.ready
    # the vehicle's own state at that moment, not just the mirror's
    assert abs(-v.state.z - 5.0) <= 0.2 and abs(v.state.vz) < 0.2, v.state
    assert abs(-s.mirror.ned[2] - 5.0) <= 0.2 and abs(s.mirror.vel[2]) < 0.2


def test_a_stalled_ground_station_tries_to_arm_before_it_gives_up():
    """Free-running at 20x, a host that stalls the ground station for 4.5 s of wall time
    hands it 90 s of vehicle time at once: that is not 90 s of refusals."""
    cfg = SessionConfig(arm_timeout_s=10.0)
    s, v = VehicleSession(cfg), Vehicle(1, params={"SIM_PREARM_S": 1000})
    t = run(s, v, 2)
    tries = s.arm_attempts
    assert s.phase is Phase.ARM and tries < cfg.arm_tries_to_fail  # refused, not yet given up on
    jump = t + 30.0  # the stall: three arm timeouts pass between two looks
    v.tick(int(jump * 1e6))
    sent = [msg for buf in s.datagrams_to_send(jump) for msg in FrameCodec(1, 1).decode(buf)]
    assert s.phase is Phase.ARM and s.error == ""
    assert any(msg.get_type() == "COMMAND_LONG" and msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM for msg in sent)
    assert s.arm_attempts == tries + 1
    # a vehicle that goes on refusing still fails it, with the reason and the tries
    run(s, v, 20)
    assert s.phase is Phase.FAILED and "Need Position Estimate" in s.error and "tries" in s.error
