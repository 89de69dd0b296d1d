"""The world behind the wire: the truth's loader and maps, the rate report on the wire, the
twin's use of what its physical UAVs measured, and the line the twin never crosses."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import QUICK_BOOT_PARAMS
from sim_in_thread import ThreadFleet

from mavtwin.envs.truth import truth_of
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import ConfigError
from mavtwin.link.session import VehicleSession
from mavtwin.model import channel
from mavtwin.model.calibration import ChannelFit, distance_db, snr_db
from mavtwin.model.scenario import ScenarioError, load, packaged_dir
from mavtwin.twin.launch import free_udp_range
from mavtwin.twin.physical import PhysicalUAVs
from sim_vehicles.server import FleetConfig
from sim_vehicles.wire import rate_report
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.world import WorldError, load_world
from sim_vehicles.world.maps import Grid, crosses, shadowing
from sim_vehicles.world.spec import Blocker, Shared, WorldFile, WorldSpec, parse_world
from sim_vehicles.world.truth import World

ROOT = Path(__file__).resolve().parents[1]


def world(spec: WorldSpec) -> World:
    return World.of(WorldFile("probe", spec, Shared()))


def write_world(tmp_path, body: str, twin: str = 'physical_rates = "reported"') -> Path:
    f = tmp_path / "w.toml"
    f.write_text(f'base = "paper"\n[twin]\n{twin}\n[world]\n{textwrap.dedent(body)}')
    return f


# -- the truth ------------------------------------------------------------------------------
def test_a_world_without_departure_is_the_twins_model_to_the_bit():
    sc = load("paper")
    xy = np.random.default_rng(3).uniform(0, 200, (9, 4, 2))
    w = load_world("paper", packaged_dir())
    assert w.loss_db is None
    assert np.array_equal(w.rates(xy), channel.rates(xy, sc.user_xy(), sc.uavs.height_m, sc.channel))
    assert np.array_equal(w.users, sc.user_xy())


def test_shadowing_has_the_asked_spread_and_correlation():
    grid = Grid.over((400.0, 400.0), 4.0)
    f = shadowing(40, grid, 30.0, np.random.default_rng(5))
    assert abs(f.std() - 1.0) < 0.1
    for lag_cells in (5, 10, 20):  # exp(-d / 30 m) at 20, 40, 80 m
        c = np.mean(f[:, :, :-lag_cells] * f[:, :, lag_cells:]) / f.var()
        assert abs(c - np.exp(-4.0 * lag_cells / 30.0)) < 0.08, (lag_cells, c)


def test_a_blocker_takes_its_loss_off_exactly_the_links_that_cross_it():
    b = Blocker(40.0, 40.0, 60.0, 60.0, 20.0)
    users = np.array([[50.0, 10.0], [10.0, 10.0]])
    pts = np.array([[50.0, 90.0], [90.0, 10.0], [50.0, 50.0], [90.0, 90.0]])
    hit = crosses(users, pts, b)
    # user 0, below the block: through it to the north, beside it to the east, into it, past it
    # to the north-east; user 1, south-west of it: only into it and across it on the diagonal
    assert hit.tolist() == [[True, False, True, False], [False, False, True, True]]
    w = world(WorldSpec(blockers=(b,)))
    r = w.rates(np.array([[[10.0, 90.0]]]))  # over users' heads: only some links cross
    free = world(WorldSpec()).rates(np.array([[[10.0, 90.0]]]))
    assert np.all(r <= free) and np.any(r < free)


@pytest.mark.parametrize("body, field", [
    ("shadowing_db = -1", "world.shadowing_db"),
    ("theta = 0", "world.theta"),
    ("correlation_m = nan", "world.correlation_m"),
    ("seed = 1.5", "world.seed"),
    ("user_gain_db = [1.0, 2.0]", "world.user_gain_db"),
    ("colour = 3", "world.colour"),
    ("[[world.blockers]]\nxy_m = [10, 10, 5, 20]\nloss_db = 10", "world.blockers[0].xy_m"),
    ("[[world.blockers]]\nxy_m = [10, 10, 15, 20]", "world.blockers[0].loss_db"),
])
def test_bad_world_values_give_one_line_errors_naming_the_field(tmp_path, body, field):
    f = write_world(tmp_path, body)
    load(f)  # the twin's side never reads [world]: it loads
    with pytest.raises(WorldError) as e:
        load_world(f, packaged_dir())
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_a_world_the_twin_could_never_see_is_refused(tmp_path):
    f = write_world(tmp_path, "shadowing_db = 4", twin="delta = 0.8")
    with pytest.raises(ScenarioError, match="twin.physical_rates"):
        load(f)


def test_the_simulator_cli_refuses_a_bad_world_in_one_line(tmp_path):
    f = write_world(tmp_path, "shadowing_db = 99")
    out = subprocess.run([sys.executable, "-m", "sim_vehicles", "--world", str(f), "--count", "1",
                          "--base-port", str(free_udp_range(1))], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == ["sim-vehicles: error: world.shadowing_db: must be in [0, 40], got 99"]


# -- the rate report on the wire --------------------------------------------------------------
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


# -- the twin on what was measured ------------------------------------------------------------
def test_reported_rates_over_mavlink_are_the_worlds_at_the_vehicles_true_positions(tmp_path):
    sc = load("paper-shadowed")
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
                np.testing.assert_allclose(uavs.rates()[0, k - 1], truth, rtol=1e-6)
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
    assert s["types"]["DEBUG_FLOAT_ARRAY"] >= 2 * 2 * 6 and g.reported == 2 * len(g.sum_rate) > 0
    for v in fl.vehicles.values():  # each logged report is the world at the position logged at its time
        pos = {ms: (n, e, d) for _, ms, n, e, d in v.pos}
        times, rep = v.whole_reports()
        assert len(times) >= 6 and all(t in pos for t in times)
        for t, r in zip(times, rep):
            np.testing.assert_allclose(r, w.rates_at_ned(*pos[t]), rtol=1e-6)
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


def test_calibration_finds_the_worlds_exponent_and_g0_from_a_wrong_start(tmp_path):
    f = write_world(tmp_path, "theta = 2.7\ng0_db = -37.0")
    sc = load(f)
    assert sc.channel.theta == 2.0  # the twin starts from the paper's model
    env = MixedWorlds(sc, 16, physical=2)
    env.reset(np.arange(16))
    rng = np.random.default_rng(0)
    rows = []
    for t in range(2 * sc.episode.slots):
        env.step(rng.integers(0, 4, (16, 4)))
        if (t + 1) % sc.episode.slots == 0:
            rows.append(env.episode_end())
    ch = env.core.model.ch
    assert abs(ch.theta - 2.7) < 1e-6 and abs(ch.g0_db + 37.0) < 1e-4
    assert rows[0]["twin_residual_mean"] < -1.0 and rows[0]["twin_residual_var"] > 0.1  # the model before the fit
    assert abs(rows[1]["twin_residual_mean"]) < 1e-6 and rows[1]["twin_residual_var"] < 1e-9  # and after


def test_the_fit_is_robust_to_blocked_links():
    rng = np.random.default_rng(1)
    x = rng.uniform(7, 24, 50_000)
    y = 94.0 - 2.3 * x + rng.normal(0, 2.0, x.size)
    y[rng.random(x.size) < 0.15] -= 25.0  # a blocker on 15 % of the links, at random
    fit = ChannelFit()
    fit.add(x, y)
    assert abs(fit.line()[1] - 2.3) < 0.02
    assert abs(np.polyfit(x, y, 1)[0] + 2.3) < 0.02  # (uncorrelated with distance: least squares agrees)
    np.testing.assert_allclose(snr_db(np.log2(1 + 10 ** (y[:3] / 10))), y[:3])
    assert distance_db(np.array([100.0]), 1.0)[0] == pytest.approx(10.0)


def test_the_physical_space_is_the_true_world():
    sc = load("paper-shadowed")
    from mavtwin.agent.dqn import DQNConfig, train

    r = train(DQNConfig(scenario="paper-shadowed", physical=2, steps=800, n_envs=16, mavlink_worlds=0,
                                learning_starts=256, batch_size=64, select_every=0))
    from mavtwin.envs.truth import world_placement

    assert r.bound_return == world_placement(sc).sum_rate * sc.episode.slots
    assert r.history[-1]["twin_residual_var"] > 0


# -- the line the twin never crosses --------------------------------------------------------
def test_the_twins_model_side_may_not_import_the_world():
    from test_architecture import rules

    table = rules()
    for pkg in ("mavtwin.model", "mavtwin.link", "mavtwin.twin", "mavtwin.planner", "mavtwin.agent"):
        assert "sim_vehicles.world" not in table[pkg], pkg
    assert "sim_vehicles.world" in table["mavtwin.envs"]  # the in-process stand-in for the vehicles


def test_a_mavlink_only_run_never_loads_the_worlds_truth():
    probe = textwrap.dedent("""
        import sys
        from mavtwin.agent.dqn import DQNConfig, train
        from mavtwin.model.scenario import load
        sc = load("paper-shadowed")
        assert sc.has_world and not hasattr(sc, "world")
        r = train(DQNConfig(scenario="paper-shadowed", physical=1, steps=100, n_envs=2, mavlink_worlds=2,
                            learning_starts=32, batch_size=32, select_every=0))
        print(r.history[-1]["twin_residual_var"] > 0, sorted(m for m in sys.modules if m.startswith("sim_vehicles.world")))
    """)
    # the physical-space score after training is in-process (the world's); cut it off here
    probe = probe.replace("from mavtwin.agent.dqn import", "import mavtwin.agent.dqn as d; d.physical_return = lambda *a, **k: 0.0\n"
                                                            "from mavtwin.agent.dqn import")
    probe = probe.replace("import sys\n", "import sys\nimport mavtwin.envs.truth as t; t.bound_return = lambda sc: 1.0\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "True []"


def test_a_scenario_built_in_code_cannot_launch_a_world():
    sc = load("paper-shadowed")
    from dataclasses import replace

    with pytest.raises(ConfigError, match="built in code"):
        truth_of(replace(sc, source=None))


def test_parse_world_defaults_are_no_departure():
    spec = parse_world({}, 100)
    assert spec == WorldSpec() and world(spec).loss_db is None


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
                np.testing.assert_allclose(uavs.rates()[0, k - 1], w.rates_at_ned(v.state.x, v.state.y, v.state.z), rtol=1e-6)
        assert uavs.measured()["staleness"]["stale_reports"] == [0, 0]
        assert all(s.traffic.by_type_in["DEBUG_FLOAT_ARRAY"] >= 8 for s in uavs.fleet.sessions)
    finally:
        if uavs is not None:
            uavs.close(land=False)
        relay.terminate()
        relay.wait(10)
        sim.close()


def test_the_oracle_judges_every_planner_in_the_world_and_bounds_them(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text('base = "paper"\n[area]\nwidth_m = 40.0\nheight_m = 32.0\n[uavs]\ncount = 2\n[users]\ncount = 9\nseed = 5\n'
                 '[episode]\nslots = 12\n[twin]\nphysical_rates = "reported"\n[world]\nshadowing_db = 8.0\ncorrelation_m = 10.0\n'
                 'theta = 2.4\n[[world.blockers]]\nxy_m = [10.0, 10.0, 20.0, 20.0]\nloss_db = 20.0\n')
    sc = load(f)
    from mavtwin.envs.truth import world_baselines, world_placement
    from mavtwin.model.baselines import FlyToPlacement, episode_return, named_baselines

    wb = world_baselines(sc)
    assert wb["planned"] == named_baselines(sc)
    w = truth_of(sc)
    assert wb["measured"]["heuristic"] == episode_return(sc, FlyToPlacement(sc), w.rates)
    assert wb["measured"]["heuristic"] != wb["planned"]["heuristic"]  # the world is not the model
    returns = [*wb["measured"].values(), wb["trajectory_on_truth"]]
    # the episode bound is proven for any rates: no policy beats it, nor the static bound x slots
    assert max(returns) <= wb["episode_upper_bound"] * (1 + 1e-9) <= wb["bound_return"] * (1 + 1e-9)
    assert wb["bound_return"] == world_placement(sc).sum_rate * sc.episode.slots
    assert wb["value_of_truth"] == wb["trajectory_on_truth"] / wb["measured"]["trajectory (best response)"] - 1


@pytest.mark.slow
@pytest.mark.parametrize("name, least", [("paper-shadowed", 0.02), ("paper-urban", 0.02)])
def test_each_shipped_world_is_worth_knowing(name, least):
    """The sizing rule: knowing the truth is worth at least 2 % to the trajectory planner."""
    out = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--scenario", name, "--json"], capture_output=True,
                         text=True, timeout=600, cwd=ROOT)
    import json

    assert out.returncode == 0, out.stderr
    world = json.loads(out.stdout)["true_world"]
    assert world["value_of_truth"] >= least


def test_the_worlds_defaults_for_shared_sections_are_the_twins():
    """The world cannot import the twin's dataclasses (it lives behind the wire), so it keeps
    its own defaults for what a file leaves out: they must be the twin's."""
    from mavtwin.model.scenario import Area, Channel, Uavs, Users

    d, ch = Shared(), Channel()
    assert (d.users, d.users_seed) == (Users().count, Users().seed)
    assert d.size_m == (Area().width_m, Area().height_m)
    assert (d.hangar_xy_m, d.height_m) == (Uavs().hangar_xy_m, Uavs().height_m)
    assert all(getattr(d, k) == getattr(ch, k) for k in ("bandwidth_hz", "g0_db", "l0_m", "theta", "power_w", "noise_dbm_per_hz"))


@pytest.mark.parametrize("noise_model, marginal", [("per_pair", False), ("per_pair", True), ("reward", False)])
def test_measured_rewards_are_the_paper_rewards_when_the_measurements_are_the_model(noise_model, marginal):
    """The reported path's association, noise draws and marginal gains are the paper path's:
    fed the model's own rates for the physical UAVs, it gives the same rewards."""
    from mavtwin.model import noise
    from mavtwin.model.calibration import TwinChannel
    from mavtwin.model.rewards import measured_rewards, slot_rewards

    sc = load("paper")
    users, h = sc.user_xy(), sc.uavs.height_m
    xy = np.random.default_rng(2).uniform(0, 200, (16, 4, 2))
    keys = np.array([noise.stream_key(s) for s in range(16)], dtype=np.uint64)
    counters = np.arange(16, dtype=np.uint64) * 7
    for k in (0, 1, 3, 4):
        if marginal and noise_model != "per_pair":
            continue
        old = slot_rewards(xy, users, sc, np.arange(4) >= k, 0.8, noise_model, keys, counters, marginal)
        phys = TwinChannel(sc.channel).rates_by_uav(xy[:, :k], users, h)
        new = measured_rewards(xy, users, h, TwinChannel(sc.channel), phys, 0.8, noise_model, keys, counters, marginal)
        for a, b in ((old.train, new.train), (old.sum_rate, new.sum_rate), (old.per_uav, new.per_uav), (old.marginal, new.marginal)):
            if a is None:
                assert b is None
            else:
                np.testing.assert_allclose(b, a, rtol=1e-12)
