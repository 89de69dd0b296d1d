"""The rate report on the wire: chunks and their checks, the simulator's payload over
MAVLink and radio-world beside any other vehicle, and replaying what was logged."""

import contextlib
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import QUICK_BOOT_PARAMS
from sim_in_thread import ThreadFleet

from mavtwin.envs.worlds import MixedWorlds
from mavtwin.link.session import VehicleSession
from mavtwin.model import channel
from mavtwin.model.scenario import load
from mavtwin.oracle.truth import truth_of
from mavtwin.twin.launch import free_udp_range
from mavtwin.twin.physical import PhysicalUAVs
from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.wire import compact_report, rate_report
from sim_vehicles.wire.codec import FrameCodec

ROOT = Path(__file__).resolve().parents[1]


def test_a_report_travels_in_chunks_and_is_assembled_whole():
    rates = np.linspace(0.5, 30.0, 130)
    chunks = rate_report.encode(12_000_000, rates)
    assert len(chunks) == 3  # 56 + 56 + 18
    tx, rx = FrameCodec(7, rate_report.RATE_COMPID), FrameCodec(255, 190)
    got = rx.decode(b"".join(tx.encode(c) for c in chunks))
    asm = rate_report.ReportAssembler(130)
    for msg in got[:2]:
        assert rate_report.is_report(msg) and asm.add(msg) is None
    assert asm.rates is None  # not whole yet
    asm.add(got[2])
    assert asm.time_ms == 12_000
    np.testing.assert_allclose(asm.rates, rates.astype(np.float32))
    asm.add(got[0])  # a late copy of a report already whole
    assert asm.dropped == 0 and asm.time_ms == 12_000


@pytest.mark.parametrize("edit, why", [
    (lambda d: d.__setitem__(5, float("nan")), "rate not finite (users 0..55)"),
    (lambda d: d.__setitem__(5, -1.0), "negative rate (-1, users 0..55)"),
    (lambda d: d.__setitem__(0, 99.0), "wrong user count (reports 99 users, the scenario has 100)"),
    (lambda d: d.__setitem__(1, 112.0), "user index out of range (first user 112"),
])
def test_a_report_that_makes_no_sense_is_dropped_counted_and_said_once(edit, why):
    sess = VehicleSession(rate_report_cfg(), name="v1")
    notes = []
    sess.on_note = notes.append
    vehicle = FrameCodec(1, 1)
    payload = FrameCodec(1, rate_report.RATE_COMPID)
    from sim_vehicles.wire.dialect import mavlink as m
    sess.receive_datagram(vehicle.encode(m.MAVLink_heartbeat_message(2, 3, 81, 4, 3, 3)), 0.0)
    good = rate_report.encode(1_000_000, np.full(100, 7.0))
    sess.receive_datagram(b"".join(payload.encode(c) for c in good), 0.1)
    assert sess.mirror.report_ms == 1000
    for t in (2_000_000, 3_000_000):
        bad = rate_report.encode(t, np.full(100, 9.0))
        edit(bad[0].data)
        sess.receive_datagram(b"".join(payload.encode(c) for c in bad), 0.2)
    assert sess.mirror.report_ms == 1000 and np.all(sess.mirror.reports.rates == 7.0)  # the good report stands
    assert sess.mirror.reports.dropped == 2 and len(notes) == 1 and why in notes[0]


def rate_report_cfg():
    from mavtwin.link.session import SessionConfig

    return SessionConfig(report_users=100)


def _close_to(got, truth, fmt: str) -> None:
    """Float reports are the world's rates as float32; compact ones within their documented bound."""
    if fmt == "float":
        np.testing.assert_allclose(got, truth, rtol=1e-6)
    else:
        assert np.abs(np.asarray(got) - truth).max() <= compact_report.error_bound(truth, 4) * (1 + 1e-3)


@pytest.mark.parametrize("fmt", ["float", "compact"])
def test_reported_rates_over_mavlink_are_the_worlds_at_the_vehicles_true_positions(tmp_path, fmt):
    sc = load("paper-shadowed")
    sc = replace(sc, twin=replace(sc.twin, report_format=fmt))
    w = truth_of(sc)
    base = free_udp_range(2)
    sim = ThreadFleet(FleetConfig(count=2, base_port=base, lockstep=True, params=tuple(QUICK_BOOT_PARAMS.items()), world=str(sc.source)))
    uavs = None
    try:
        uavs = PhysicalUAVs(sc, 1, 2, [f"udpout:127.0.0.1:{base + k}" for k in range(2)], f"udpout:127.0.0.1:{base - 1}",
                            log_dir=tmp_path)
        env = MixedWorlds(sc, 4, physical=2, uavs=uavs)
        env.reset([0, 1, 2, 3])
        env.home()
        for t in range(6):
            env.step(np.array([[1, 0, 1, 0]] * 4) if t < 3 else np.array([[0, 1, 0, 1]] * 4))
            for k in (1, 2):
                v = sim.vehicle(k)
                truth = w.rates_at_ned(v.state.x, v.state.y, v.state.z)  # the simulator's own state
                _close_to(uavs.rates()[0, k - 1], truth, fmt)
            xy_phys, phys = env.core.measured
            # MAVLink world 0 trains on its reports; in-process worlds measure the same world at theirs
            np.testing.assert_allclose(phys[0], uavs.rates()[0])
            np.testing.assert_array_equal(phys[1:], w.rates_by_uav(xy_phys[1:]))
        st = uavs.measured()["staleness"]
        assert st["stale_reports"] == [0, 0] and st["bad_reports"] == [0, 0]
    finally:
        if uavs is not None:
            uavs.close(land=False)
        sim.close()
    # the .tlog holds the reports: a replay judges the flight on them, not on the twin's model
    from mavtwin.tlog.replay import load_logs, summarise

    s, fl, g = summarise(load_logs([tmp_path / "vehicle-01.tlog", tmp_path / "vehicle-02.tlog"]), sc)
    assert s["types"]["DEBUG_FLOAT_ARRAY" if fmt == "float" else "TUNNEL"] >= 2 * (2 if fmt == "float" else 1) * 6
    assert g.reported == 2 * len(g.sum_rate) > 0
    for v in fl.vehicles.values():  # each logged report is the world at the position logged at its time
        pos = {ms: (n, e, d) for _, ms, n, e, d in v.pos}
        times, rep = v.whole_reports()
        assert len(times) >= 6 and all(t in pos for t in times)
        for t, r in zip(times, rep):
            _close_to(r, w.rates_at_ned(*pos[t]), fmt)
    truth = channel.sum_rate(w.rates(g.xy[1:]))  # the world at the slot grid's positions (a few ms off the reports')
    model = channel.sum_rate_noiseless(g.xy[1:], sc.user_xy(), sc.uavs.height_m, sc.channel)
    np.testing.assert_allclose(g.sum_rate, truth, rtol=0.02)
    assert np.all(np.abs(g.sum_rate - model) > np.abs(g.sum_rate - truth))


def test_without_a_world_the_vehicles_bring_up_says_what_is_missing():
    sc = load("paper-shadowed")
    base = free_udp_range(1)
    sim = ThreadFleet(FleetConfig(count=1, base_port=base, lockstep=True, params=tuple(QUICK_BOOT_PARAMS.items())))
    try:
        with pytest.raises(Exception, match="rate reports .*sim-vehicles --world"):
            from mavtwin.twin.fleet import PhysicalFleet
            from mavtwin.twin.physical import session_config
            fleet = PhysicalFleet([f"udpout:127.0.0.1:{base}"], f"udpout:127.0.0.1:{base - 1}", session_config(sc))
            try:
                fleet.bring_up(timeout_s=1.5)
            finally:
                fleet.close(land=False)
    finally:
        sim.close()


def test_the_radio_world_relay_gives_any_vehicle_a_payload_the_twin_trains_on():
    """A vehicle with no world of its own (the simulator without --world stands in for SITL),
    behind the radio-world relay: the twin's code is the same, and its reports are the world's."""
    sc = load("paper-shadowed")
    w = truth_of(sc)
    base, relay_base = free_udp_range(2), free_udp_range(2)
    sim = ThreadFleet(FleetConfig(count=2, base_port=base, lockstep=True, params=tuple(QUICK_BOOT_PARAMS.items())))
    relay = subprocess.Popen([sys.executable, "-m", "sim_vehicles.world", "--world", "paper-shadowed", "--vehicles",
                              f"udpout:127.0.0.1:{base},udpout:127.0.0.1:{base + 1}", "--base-port", str(relay_base)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    uavs = None
    try:
        assert relay.stdout.readline().startswith("radio-world: paper-shadowed's world for 2 vehicle(s)")
        uavs = PhysicalUAVs(sc, 1, 2, [f"udpout:127.0.0.1:{relay_base + k}" for k in range(2)], f"udpout:127.0.0.1:{base - 1}")
        env = MixedWorlds(sc, 1, physical=2, uavs=uavs)
        env.reset([0])
        env.home()
        for _ in range(4):
            env.step(np.array([[1, 0, 2, 3]]))
            for k in (1, 2):
                v = sim.vehicle(k)
                _close_to(uavs.rates()[0, k - 1], w.rates_at_ned(v.state.x, v.state.y, v.state.z), "compact")
        assert uavs.measured()["staleness"]["stale_reports"] == [0, 0]
        assert all(s.traffic.by_type_in["TUNNEL"] >= 4 for s in uavs.fleet.sessions)  # the default: compact, one frame a report
    finally:
        if uavs is not None:
            uavs.close(land=False)
        relay.terminate()
        relay.wait(10)
        sim.close()


def test_a_report_that_never_comes_is_a_stale_slot_and_the_last_one_stands_in():
    """Sans-IO: a world-measuring vehicle and a session wired in memory; one slot's report is
    lost on the way, and only the rate reports of that slot are stale."""
    from conftest import quick_vehicle

    from mavtwin.link.session import SessionConfig, VehicleSession
    from mavtwin.model.scenario import packaged_dir
    from mavtwin.twin.slot_sync import SlotSync
    from sim_vehicles.wire.dialect import mavlink as m
    from sim_vehicles.world import load_world

    pos = m.MAVLINK_MSG_ID_LOCAL_POSITION_NED
    s = VehicleSession(SessionConfig(streams_hz=((pos, 1.0), (m.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0)), report_users=100))
    v = quick_vehicle(1, world=load_world("paper-shadowed", packaged_dir()))
    up, autopilot, payload = FrameCodec(255, 190), FrameCodec(1, 1), FrameCodec(1, rate_report.RATE_COMPID)
    sync = SlotSync(1, 1000, sample_ms=1000, reports=True)
    t = 0

    def to(t_us: int, drop=lambda msg: False) -> None:
        nonlocal t
        while t < t_us:
            t = min(t + 50_000, t_us)
            for buf in s.datagrams_to_send(t / 1e6):
                for msg in up.decode(buf):
                    v.receive(msg, t)
            for msg in v.tick(t):
                if not drop(msg):
                    codec = payload if getattr(msg, "sender_compid", 1) == rate_report.RATE_COMPID else autopilot
                    s.receive_datagram(codec.encode(msg), t / 1e6)

    to(15_000_000)
    assert s.ready and s.mirror.report_ms > 0
    # restart both streams now, as the twin aligns them before an episode: samples then land on slot ends
    s.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, pos, 1e6)
    s.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY, 1e6, component=rate_report.RATE_COMPID)
    to(t + 1)
    start_us = t
    for k, lose in enumerate((False, True, False), 1):
        to(start_us + 1_000_000 * k, drop=lambda msg: lose and msg.get_type() == "DEBUG_FLOAT_ARRAY")
        sync.begin_lockstep(t // 1000)
        assert sync.done([s.mirror], [False]) is (not lose)  # the slot waits for its report too
        held = s.mirror.reports.rates.copy()
        sync.finish([s.mirror])
        np.testing.assert_array_equal(s.mirror.reports.rates, held)
    st = sync.staleness([0])
    assert st["stale_reports"] == [1] and st["stale_slots"] == [0]  # the position came: only the report is stale


@contextlib.contextmanager
def _one_reporting_uav(sc):
    """One lockstep world-measuring vehicle in a thread, brought up by PhysicalUAVs."""
    base = free_udp_range(1)
    sim = ThreadFleet(FleetConfig(count=1, base_port=base, lockstep=True, params=tuple(QUICK_BOOT_PARAMS.items()), world=str(sc.source)))
    uavs = None
    try:
        uavs = PhysicalUAVs(sc, 1, 1, [f"udpout:127.0.0.1:{base}"], f"udpout:127.0.0.1:{base - 1}")
        yield uavs
    finally:
        if uavs is not None:
            uavs.close(land=False)
        sim.close()


def test_bring_up_sees_the_reports_come_then_turns_them_off_until_the_first_slot():
    with _one_reporting_uav(load("paper-shadowed")) as uavs:
        s = uavs.fleet.sessions[0]
        up_s = uavs.fleet.clock.time_ms / 1000
        at_bring_up = s.traffic.by_type_in["TUNNEL"]
        # the one that showed they come, and at most one in flight when the off went out; a
        # report a second over the takeoff's seconds before
        assert 1 <= at_bring_up <= 2 and up_s > 8, (at_bring_up, up_s)
        for _ in range(3):
            uavs.fly(uavs.xy() + np.array([5.0, 0.0]))
        assert s.traffic.by_type_in["TUNNEL"] - at_bring_up == 3  # one a slot again, from the first slot
        assert uavs.measured()["staleness"]["stale_reports"] == [0]


def test_a_report_period_sends_one_report_every_few_slots_and_the_model_stands_in_between():
    sc = load("paper-shadowed")
    with _one_reporting_uav(replace(sc, twin=replace(sc.twin, report_every=3))) as uavs:
        s = uavs.fleet.sessions[0]
        before = s.traffic.by_type_in["TUNNEL"]
        fresh = []
        for _ in range(6):
            uavs.fly(uavs.xy() + np.array([5.0, 0.0]))
            fresh.append(bool(np.isfinite(uavs.rates()).all()))
        assert fresh == [False, False, True, False, False, True]  # reports on slots 3 and 6, NaN (the model) between
        assert s.traffic.by_type_in["TUNNEL"] - before == 2
        assert uavs.measured()["staleness"]["stale_reports"] == [0]  # a slot between reports waits for none


@pytest.mark.parametrize("bad", [0, -1, 1.5, 51, True])
def test_a_report_period_must_be_whole_slots_within_an_episode(bad):
    from mavtwin.errors import ConfigError
    from mavtwin.model.scenario import validate

    sc = load("paper-shadowed")
    with pytest.raises(ConfigError, match=r"twin\.report_every.*whole number of slots"):
        validate(replace(sc, twin=replace(sc.twin, report_every=bad)))
