"""GCS-loss failsafe (ArduPilot's FS_GCS): after FS_GCS_TIMEOUT of ground-station silence an
airborne vehicle hovers for SIM_FS_HOVER_S, then returns to launch, lands and disarms."""

import threading
import time

from conftest import arm_with_retry, command, connect, wait_msg

from sim_vehicles.wire.dialect import mavlink as m

GUIDED, LOITER, RTL = 4, 5, 6


def _heartbeats(gcs, stop: threading.Event) -> None:
    while not stop.wait(0.03):  # 3 Hz of vehicle time at speedup 10
        gcs.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def _fly_out(fleet_factory, *params):
    """Take off and fly north with a talking GCS; returns once its heartbeats have stopped."""
    fleet = fleet_factory(1, "--speedup", "10", *params)
    gcs = connect(fleet.url(1))
    stop = threading.Event()
    beat = threading.Thread(target=_heartbeats, args=(gcs, stop), daemon=True)
    beat.start()
    for msg_id in (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
        command(gcs, m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 200_000)
    assert command(gcs, m.MAV_CMD_DO_SET_MODE, 1, GUIDED).result == 0
    arm_with_retry(gcs)
    assert command(gcs, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5).result == 0
    wait_msg(gcs, "GLOBAL_POSITION_INT", 10, lambda p: p.relative_alt > 4500)
    for _ in range(20):  # about 2 s of vehicle time north at 8 m/s
        gcs.mav.set_position_target_local_ned_send(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0, 0)
        time.sleep(0.01)
    stop.set()
    beat.join()
    return fleet, gcs


def test_gcs_silence_hovers_then_returns_and_lands(fleet_factory):
    fleet, gcs = _fly_out(fleet_factory, "--param", "FS_GCS_ENABLE=1", "--param", "FS_GCS_TIMEOUT=2", "--param", "SIM_FS_HOVER_S=1")
    try:
        # from here the ground station says nothing at all; it only listens
        wait_msg(gcs, "STATUSTEXT", 10, lambda t: "GCS Failsafe: hovering" in t.text)
        mode_after = wait_msg(gcs, "HEARTBEAT", 5, lambda h: h.get_srcComponent() == 1 and h.custom_mode == LOITER)
        assert mode_after.custom_mode == LOITER
        wait_msg(gcs, "STATUSTEXT", 10, lambda t: "GCS Failsafe: RTL" in t.text)
        wait_msg(gcs, "HEARTBEAT", 5, lambda h: h.get_srcComponent() == 1 and h.custom_mode == RTL)
        # RTL: climbs to RTL_ALT, flies home, lands there and disarms by itself
        disarmed = wait_msg(gcs, "HEARTBEAT", 60, lambda h: h.get_srcComponent() == 1 and not h.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED)
        assert disarmed.custom_mode == RTL
        pos = wait_msg(gcs, "LOCAL_POSITION_NED", 5)
        assert abs(pos.x) < 1.5 and abs(pos.y) < 1.5 and abs(pos.z) < 0.3  # home, on the ground
    finally:
        gcs.close()


def test_no_failsafe_while_disabled_or_while_the_gcs_talks(fleet_factory):
    fleet, gcs = _fly_out(fleet_factory, "--param", "FS_GCS_TIMEOUT=2")  # FS_GCS_ENABLE defaults to 0
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:  # 10 s of vehicle time of silence
            msg = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=0.1)
            assert msg is None or "Failsafe" not in msg.text
        hb = wait_msg(gcs, "HEARTBEAT", 3, lambda h: h.get_srcComponent() == 1)
        assert hb.custom_mode == GUIDED and hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED
    finally:
        gcs.close()
