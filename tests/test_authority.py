"""Only the ground station that armed a vehicle (or one on the allow-list) may fly it; any
other system is refused with COMMAND_ACK DENIED, yet may still watch."""

from conftest import arm_with_retry, command, connect

from sim_vehicles.wire.dialect import mavlink as m

GUIDED = 4


def test_the_arming_gcs_owns_the_vehicle_until_it_disarms(fleet_factory):
    fleet = fleet_factory(1, "--speedup", "4")
    a, b = connect(fleet.url(1), source_system=255), connect(fleet.url(1), source_system=200)
    try:
        assert command(a, m.MAV_CMD_DO_SET_MODE, 1, GUIDED).result == 0
        arm_with_retry(a)
        for cmd, *p in ((m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5), (m.MAV_CMD_COMPONENT_ARM_DISARM, 0),
                        (m.MAV_CMD_DO_SET_MODE, 1, 9)):
            assert command(b, cmd, *p).result == m.MAV_RESULT_DENIED
        b.mav.set_position_target_local_ned_send(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0, 0)
        assert command(b, m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0  # watching is fine
        assert command(a, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5).result == 0
        assert command(a, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196).result == 0  # forced disarm: it gives control up
        assert command(b, m.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196).result == 0  # now b may take it
        assert command(a, m.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == m.MAV_RESULT_DENIED
    finally:
        a.close()
        b.close()
    ignored = fleet.stop()["vehicles"][0]["ignored"]
    assert ignored["not_in_control"] == 5  # 3 denied commands, the set-point, a's last disarm


def test_an_allow_list_admits_only_its_systems(fleet_factory):
    fleet = fleet_factory(1, "--speedup", "4", "--allow-sysid", "200")
    a, b = connect(fleet.url(1), source_system=255), connect(fleet.url(1), source_system=200)
    try:
        assert command(a, m.MAV_CMD_DO_SET_MODE, 1, GUIDED).result == m.MAV_RESULT_DENIED
        assert command(b, m.MAV_CMD_DO_SET_MODE, 1, GUIDED).result == 0
        arm_with_retry(b)
        assert command(a, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196).result == m.MAV_RESULT_DENIED
    finally:
        a.close()
        b.close()
