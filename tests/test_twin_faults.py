"""Faults seen through the env: a vehicle that dies mid-episode, the physical-space mode."""

import signal
import time

import pytest
from conftest import HOST, free_port

from mavtwin.envs.mixed_fleet import MixedFleetEnv
from mavtwin.link.session import SessionConfig
from mavtwin.twin.fleet import PhysicalFleet


def test_killed_vehicle_truncates_within_bounded_time(fleet_factory):
    fleet = fleet_factory(1, "--lockstep")
    env = MixedFleetEnv(physical=1, vehicles=fleet.urls, clock=fleet.clock_url)
    try:
        env.reset(seed=0)
        for _ in range(3):
            _, _, _, trunc, _ = env.step(0)
            assert not trunc
        fleet.proc.send_signal(signal.SIGKILL)
        fleet.proc.wait()
        t0 = time.monotonic()
        _, r, term, trunc, info = env.step(0)
        assert time.monotonic() - t0 < 10.0
        assert trunc and not term and r == 0.0
        # the whole fleet process died: its lockstep clock is the first thing to go silent
        assert "lockstep clock did not answer" in info["lost"]
        with pytest.raises(RuntimeError, match="lost vehicle"):
            env.step(0)
    finally:
        env.close()


def test_free_running_vehicle_flagged_lost_by_heartbeat(fleet_factory):
    proc = fleet_factory(1, "--speedup", "4")
    fleet = PhysicalFleet(proc.urls, None, SessionConfig())
    try:
        fleet.bring_up(timeout_s=30)
        fleet.step([(4.0, 0.0, 0.0)])
        proc.proc.send_signal(signal.SIGKILL)
        proc.proc.wait()
        t0 = time.monotonic()
        try:
            fleet.step([(4.0, 0.0, 0.0)])
            raise AssertionError("step succeeded with the vehicle dead")
        except Exception as exc:
            assert "lost" in str(exc)
        assert time.monotonic() - t0 < 8.0
    finally:
        fleet.close(land=False)


def test_physical_space_mode_flies_all_uavs_without_noise():
    env = MixedFleetEnv(physical_space=True, launch=True, delta=3.0)
    try:
        assert env.physical == 4 and env.delta == 0.0
        env.reset(seed=0)
        for a in (1 + 4 + 16 + 64, 0, 255):
            _, r, _, _, info = env.step(a)
            assert r == info["sum_rate"]  # the physical space has no noise
        assert info["traffic_bytes"] > 0 and info["energy_j"] > 0
        assert len(env.traffic()) == 4
    finally:
        env.close()


def test_udpin_link_to_a_streaming_fleet(fleet_factory):
    port = free_port()
    proc = fleet_factory(1, "--speedup", "4", "--gcs", f"udpout:{HOST}:{port}")
    fleet = PhysicalFleet([f"udpin:{HOST}:{port}"], None, SessionConfig())
    try:
        fleet.bring_up(timeout_s=30)
        assert fleet.sessions[0].ready and fleet.mirrors[0].sysid == 1
    finally:
        fleet.close()
    assert proc.alive()


def test_a_relaunched_lockstep_fleet_is_renewed_not_taken_by_a_pilot(fleet_factory):
    """The fleet dies between slots and comes back on the same ports before the twin notices:
    its vehicles answer in their boot mode, which must read as a restart (the clock went back),
    never as a pilot's take, so that rejoin brings them up again instead of waiting for one."""
    from mavtwin.twin.lost_vehicles import VehicleLost

    first = fleet_factory(1, "--lockstep")
    fleet = PhysicalFleet(first.urls, first.clock_url, SessionConfig())
    try:
        fleet.bring_up(timeout_s=30)
        for _ in range(3):
            fleet.step([(2.0, 0.0, 0.0)])
        before = fleet.clock.time_ms
        first.proc.send_signal(signal.SIGKILL)
        first.proc.wait()
        fleet_factory(1, "--lockstep", base_port=first.base_port)
        time.sleep(1.0)  # the new fleet is up: it answers the next advance
        with pytest.raises(VehicleLost, match=f"clock went back from {before} to"):
            fleet.step([(2.0, 0.0, 0.0)])
        assert fleet.fleet_restarted  # (its boot-mode heartbeat may already read as a take: rejoin renews it anyway)
        fleet.rejoin(timeout_s=60)
        assert fleet.sessions[0].ready and not fleet.fleet_restarted
        fleet.step([(2.0, 0.0, 0.0)])
        assert fleet.clock.time_ms < before  # flying on the new fleet's clock
    finally:
        fleet.close(land=False)
