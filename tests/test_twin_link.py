"""The twin's link against a simulated fleet over real UDP: mirroring, traffic, bring-up."""

import contextlib
import time

import pytest
from conftest import QUICK_BOOT_PARAMS
from sim_in_thread import CountingRelay, ThreadFleet

from mavtwin.link.session import Phase, SessionConfig
from mavtwin.twin.fleet import PhysicalFleet
from mavtwin.twin.launch import free_udp_range
from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.wire.dialect import mavlink as m

# what the twin asks for in lockstep (twin/physical.py): battery only every 5 slots
TWIN_STREAMS = ((m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1.0), (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.2),
                (m.MAVLINK_MSG_ID_BATTERY_STATUS, 0.2))
STREAMS = (
    (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1.0),
    (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 1.0),
    (m.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0),
)


@contextlib.contextmanager
def relayed_fleet(streams, params=(), **fleet_kw):
    """Two lockstep vehicles in this process (their state readable), reached through counting
    relays, and the twin's PhysicalFleet on them: yields (sim, relays, fleet)."""
    base = free_udp_range(2)
    sim = ThreadFleet(FleetConfig(count=2, base_port=base, lockstep=True, params=(*QUICK_BOOT_PARAMS.items(), *params)))
    relays = [CountingRelay(("127.0.0.1", base + k)) for k in range(2)]
    fleet = None
    try:
        fleet = PhysicalFleet([f"udpout:127.0.0.1:{r.port}" for r in relays], f"udpout:127.0.0.1:{base - 1}",
                              SessionConfig(takeoff_alt_m=5.0, streams_hz=streams), tau_s=1.0, **fleet_kw)
        yield sim, relays, fleet
    finally:
        if fleet:
            fleet.close(land=False)
        for r in relays:
            r.close()
        sim.close()


def test_lockstep_mirror_matches_simulator_and_traffic_matches_the_wire():
    # pre-arm checks pass at 6 s, well after the position estimate: the twin must retry arming
    with relayed_fleet(STREAMS, params=(("SIM_PREARM_S", 6.0),)) as (sim, relays, fleet):
        fleet.bring_up(timeout_s=30)
        for s in fleet.sessions:
            # refused while pre-arm checks fail, retried with back-off, then accepted
            assert s.arm_attempts >= 2 and s.ready
        assert all(sim.vehicle(k).autopilot.armed for k in (1, 2))
        fleet.align_streams()
        for i in range(20):
            # vehicle 2 sinks 3 m, not into the ground: a landed copter ignores set-points
            v = [(8.0, 0.0, 0.0), (0.0, -6.0, 0.3)] if i < 10 else [(0.0, 8.0, 0.0), (5.0, 5.0, -0.5)]
            fleet.step(v)
            for k, mir in enumerate(fleet.mirrors, 1):
                s = sim.vehicle(k).state
                # the twin's sample is stamped at the slot's end and is the simulator's state then
                assert mir.position_ms == sim.vehicle(k).now_us // 1000 == fleet.clock.time_ms
                assert mir.ned == pytest.approx((s.x, s.y, s.z), abs=1e-3)
                # the velocity is the estimate's: the truth plus its error at that instant (SIM_VEL_NOISE)
                nx, ny, nz = sim.vehicle(k).velocity_noise()
                assert mir.vel == pytest.approx((s.vx + nx, s.vy + ny, s.vz + nz), abs=1e-3)
        assert fleet.mirrors[0].ned[0] > 60  # it really flew
        fleet.align_streams()
        fleet.go_home(5.0)
        for k in (1, 2):  # homing ends settled over home: at altitude and no longer climbing or sinking
            st = sim.vehicle(k).state
            assert (st.x**2 + st.y**2) ** 0.5 < 0.6 and abs(-st.z - 5.0) <= 0.25 and abs(st.vz) < 0.25, st
        time.sleep(0.3)  # let the relays finish forwarding
        for s, r in zip(fleet.sessions, relays):
            assert s.traffic.bytes_out == r.to_vehicle
            assert s.traffic.bytes_in == r.to_twin
            assert s.traffic.lost == 0 and s.traffic.msgs_in > 40
            assert s.traffic.by_type_out["SET_POSITION_TARGET_LOCAL_NED"] >= 20  # 20 slots, then homing
        assert all(m.energy_j > 0 for m in fleet.mirrors)


def test_free_running_with_speedup(fleet_factory):
    fleet_proc = fleet_factory(2, "--speedup", "5")
    fleet = PhysicalFleet(fleet_proc.urls, None, SessionConfig(streams_hz=((m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 4.0), (m.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0))), tau_s=1.0)
    try:
        fleet.bring_up(timeout_s=30)
        t_vehicle = fleet.mirrors[0].position_ms
        t0 = time.monotonic()
        for _ in range(5):
            fleet.step([(8.0, 0.0, 0.0), (0.0, 8.0, 0.0)])
        wall = time.monotonic() - t0
        elapsed_ms = fleet.mirrors[0].position_ms - t_vehicle
        assert elapsed_ms >= 5000  # slots timed on the vehicle's clock...
        assert wall < 3.0  # ...which runs 5x faster than the wall
        assert fleet.mirrors[0].ned[0] > 20 and fleet.mirrors[1].ned[1] > 20
    finally:
        fleet.close()


def test_bring_up_failure_is_clear(fleet_factory):
    fleet_proc = fleet_factory(1, "--lockstep", "--param", "SIM_PREARM_S=120")
    cfg = SessionConfig(arm_timeout_s=5.0)
    fleet = PhysicalFleet(fleet_proc.urls, fleet_proc.clock_url, cfg)
    try:
        with pytest.raises(Exception, match="refused to arm.*Need Position Estimate"):
            fleet.bring_up(timeout_s=30)
        assert fleet.sessions[0].phase is Phase.FAILED
    finally:
        fleet.close(land=False)


def test_priced_bytes_are_the_tlog_bytes_and_the_wire_bytes(tmp_path):
    """The priced period runs from opening the links to each vehicle's ACK of the closing
    NAV_LAND: then the priced traffic, the .tlog and a counting relay agree to the byte, and the
    priced energy is the battery's at that instant."""
    from sim_vehicles.wire.tlog_read import read

    with relayed_fleet(TWIN_STREAMS, log_dir=tmp_path) as (sim, relays, fleet):
        fleet.bring_up(timeout_s=30)
        fleet.align_streams()
        for i in range(120):  # two minutes of flight: about 25 kJ, so BATTERY_STATUS's 100 J steps are < 0.5 %
            fleet.step([(8.0 if i % 20 < 10 else -8.0, 0.0, 0.0), (0.0, 8.0 if i % 20 < 10 else -8.0, 0.0)])
        fleet.close(land=True)
        assert all(sim.vehicle(k).autopilot.mode.name == "LAND" for k in (1, 2))
        for k, s in enumerate(fleet.sessions, 1):
            # the priced energy is the battery's at the period's end (a sample asked for then),
            # not the last 5-slot stream sample: within 0.5 % of the vehicle's own counter
            own = sim.vehicle(k).battery.energy_j
            assert abs(s.mirror.energy_j - own) <= 0.005 * own, (s.mirror.energy_j, own)
        time.sleep(0.3)  # let the relays finish forwarding
        for k, (s, r) in enumerate(zip(fleet.sessions, relays), 1):
            log = read(tmp_path / f"vehicle-{k:02d}.tlog")
            out = sum(len(f.raw) for f in log.frames if f.src[0] == 255)
            inn = sum(len(f.raw) for f in log.frames if f.src[0] == k)
            assert s.acks[m.MAV_CMD_NAV_LAND] == 1  # the closing ACK is inside the priced period
            assert s.traffic.bytes_out == out == r.to_vehicle, (s.traffic.bytes_out, out, r.to_vehicle)
            assert s.traffic.bytes_in == inn == r.to_twin, (s.traffic.bytes_in, inn, r.to_twin)
