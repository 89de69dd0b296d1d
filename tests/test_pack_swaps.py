"""Battery-aware training: the twin watches each physical UAV's pack, lands the ones that
cannot fly the next episode and keep the reserve, waits for a new pack, and trains on from
where it was. Real lockstep sim-vehicles fleets over UDP; the small packs come from
BATT_CAPACITY, as a user would set them (``--sim-params``), and the new ones from the
simulator's ground crew (SIM_BATT_SWAP_S) or from the test acting as one."""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest
import torch
from conftest import command
from conftest import quick_vehicle as Vehicle
from pymavlink import mavutil
from test_session import run

from mavtwin.agent.config import DQNConfig, RunConfig
from mavtwin.agent.supervisor import TrainingStopped
from mavtwin.agent.trainer import Trainer
from mavtwin.errors import ConfigError
from mavtwin.link.energy_estimate import pack_left_j
from mavtwin.link.session import Phase, VehicleSession
from mavtwin.model.scenario import load
from mavtwin.twin.battery_reserve import episode_model_j, home_reserve_j, swaps_due
from mavtwin.twin.physical import PhysicalUAVs
from sim_vehicles.wire.dialect import mavlink as m

SMALL = "BATT_CAPACITY=1500"
"""About 65 kJ full: one episode of `paper` (about 28 kJ flown) and the 24.8 kJ reserve, not two."""


def test_a_swap_is_due_where_the_pack_cannot_fly_an_episode_and_keep_the_reserve():
    assert swaps_due([50e3, 40e3, math.nan], [20e3, 20e3, 20e3], 25e3) == [1]  # 40 < 45; NaN: cannot judge, never due
    assert swaps_due([45e3], [20e3], 25e3) == []  # exactly the need: it flies
    assert pack_left_j(50, 1000, 12.0) == pytest.approx(0.5 * 3600 * 12.0)
    assert math.isnan(pack_left_j(-1, 1000, 12.0)) and math.isnan(pack_left_j(50, math.nan, 12.0))
    sc = load("paper")
    assert 0 < home_reserve_j(sc) < episode_model_j(sc) * 2  # the reserve is one trip home, not a second episode


def test_the_twins_own_landing_is_not_a_takeover_and_a_new_pack_brings_it_up_again():
    s, v = VehicleSession(name="uav0"), Vehicle(1)
    run(s, v, 15)
    assert s.phase is Phase.READY
    s.land_for_pack(v.now_us / 1e6)
    run(s, v, 20)
    assert s.phase is Phase.LANDING and not s.left_guided and not v.autopilot.armed  # in LAND, disarmed: ours
    s.relaunch(v.now_us / 1e6)
    run(s, v, 20)
    assert s.phase is Phase.READY and v.autopilot.armed


def test_a_landing_command_lost_on_the_way_is_sent_again_until_acknowledged():
    # a 20 %-loss link lost the one NAV_LAND: the swap then waited for a landing that never came
    s, v = VehicleSession(name="uav0"), Vehicle(1)
    run(s, v, 15)
    t = v.now_us / 1e6
    s.land_for_pack(t)
    assert s.datagrams_to_send(t)  # the NAV_LAND, lost: the vehicle never sees it
    run(s, v, 20)
    assert s.sent[m.MAV_CMD_NAV_LAND] == 2 and s.acks[m.MAV_CMD_NAV_LAND] == 1  # once again, then no more
    assert s.phase is Phase.LANDING and not v.autopilot.armed

def _fly_episode(u: PhysicalUAVs) -> None:
    for t in range(u.sc.episode.slots):
        u.fly(u.xy() + np.array([8.0 if (t // 10) % 2 == 0 else -8.0, 0.0]))


def test_a_low_pack_is_landed_swapped_and_flown_again_between_episodes_with_the_swap_its_own_phase():
    sc = load("paper")
    lines: list[str] = []
    u = PhysicalUAVs(sc, 1, 2, sim_params=(SMALL,), say=lines.append, swap_s=60)
    try:
        u.home()
        assert u.fleet.packs == [1, 1]  # a full small pack flies the first episode
        _fly_episode(u)
        u.home()
        assert u.fleet.packs == [2, 2]
        assert [s.ready for s in u.fleet.sessions] == [True, True]
        left = u.fleet.pack_left_j()
        assert all(x > 0.9 * 68e3 for x in left), left  # back up on new packs
        assert sum("landing for a new pack" in x for x in lines) == 2 and sum("taking off on pack 2" in x for x in lines) == 2
        got = u.measured()
        assert got["packs"] == [2, 2]
        swap = got["phases"]["swap"]
        assert swap["traffic_bytes"] > 0 and swap["energy_j"] > 0
        assert sum(p["traffic_bytes"] for p in got["phases"].values()) == got["traffic_bytes"]
        assert sum(p["energy_j"] for p in got["phases"].values()) == pytest.approx(got["energy_j"])
    finally:
        u.close()


def test_a_pack_that_drains_faster_than_planned_ends_the_episode_mid_way():
    sc = load("paper")
    u = PhysicalUAVs(sc, 1, 1, sim_params=(SMALL,), say=lambda line: None, swap_s=60)
    try:
        u.home()
        assert u.fleet.packs == [1]
        with pytest.raises(Exception, match="below the reserve .* mid-episode") as err:
            for _ in range(3):  # an episode longer than planned: no homing between
                _fly_episode(u)
        assert type(err.value).__name__ == "PackLow"
        left = u.fleet.pack_left_j()[0]
        assert 0.7 * u.reserve_j < left < u.reserve_j  # caught at the reserve (one battery sample every 5 slots), not at empty
        u.home()
        assert u.fleet.packs == [2]
    finally:
        u.close()


def _trainer(capacity: int, run_dir=None, steps: int = 800, **run) -> Trainer:
    cfg = DQNConfig(scenario="paper", physical=2, seed=0, steps=steps, n_envs=2, mavlink_worlds=1, select_every=0,
                    learning_starts=100, curve_every=0, batch_size=32, checkpoint_every=200)
    return Trainer(cfg, RunConfig(sim_params=(f"BATT_CAPACITY={capacity}",), **run), run_dir=run_dir)


def test_a_run_that_swaps_every_pack_counts_as_one_that_never_swapped():
    swapped, never = _trainer(1500), _trainer(100_000)
    swapped.run_all()
    never.run_all()
    assert swapped.env.measured()["packs"] == [8, 8] and never.env.measured()["packs"] == [1, 1]  # a swap between every two episodes
    assert swapped.loop.steps == never.loop.steps == 800
    assert len(swapped.loop.history) == len(never.loop.history) == 8
    ra, rb = swapped.agent.replay, never.agent.replay
    assert ra.size == rb.size
    # up to the first swap (the first episode) the transitions are the same to the bit; after it
    # the vehicles start from where their takeoff put them, so the flights differ as any two do
    first = 2 * (50 - DQNConfig().n_step + 1)
    for name in ("obs", "next_obs", "heads", "ret", "disc"):
        assert torch.equal(getattr(ra, name)[:first], getattr(rb, name)[:first]), name
    phases = swapped._phases()
    assert phases["swap"]["energy_j"] > 0 and never._phases()["swap"]["energy_j"] == 0


def test_a_swap_that_never_comes_saves_and_stops_and_the_run_resumes_after_it(tmp_path, fleet_factory):
    fleet = fleet_factory(2, "--lockstep", "--param", SMALL + ",SIM_BATT_SWAP_S=0")  # no simulated crew: the test is the crew
    kw = {"vehicles": tuple(fleet.urls), "clock": fleet.clock_url, "swap_s": 2.0}
    cfg = DQNConfig(scenario="paper", physical=2, seed=0, steps=200, n_envs=2, mavlink_worlds=1, select_every=0,
                    learning_starts=100, curve_every=0, batch_size=32, checkpoint_every=100)
    with pytest.raises(TrainingStopped, match="stopped at step 100: no new pack within 2 s") as err:
        Trainer(cfg, RunConfig(**kw), run_dir=tmp_path).run_all()  # the first episode's end: both packs low, no crew
    assert "waiting for a new pack" in str(err.value) and "--resume" in str(err.value)
    assert (tmp_path / "checkpoint.pt").is_file()
    for sysid, url in enumerate(fleet.urls, 1):  # the ground crew: a new pack in each landed vehicle (the simulator's swap)
        conn = mavutil.mavlink_connection(url, source_system=250, source_component=190, dialect="ardupilotmega")
        assert command(conn, m.MAV_CMD_BATTERY_RESET, 0, 100, target=sysid).result == m.MAV_RESULT_ACCEPTED
        conn.close()
    t = Trainer(cfg, RunConfig(**kw), run_dir=tmp_path, resume=True)
    t.run_all()
    assert t.loop.steps == 200 and len(t.loop.history) == 2  # no transition lost or counted twice
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["training_packs"] == [1, 1]  # this session's fleet: the crew's packs, flown from the resume; none after the last episode
    assert res["training_cost_phases"]["swap"]["energy_j"] > 0  # the first session's landing for the swap, carried by the checkpoint


def test_bad_swap_settings_are_refused():
    with pytest.raises(ConfigError, match="swap_s"):
        RunConfig(swap_s=-1)
    with pytest.raises(ConfigError, match="NAME=VALUE"):
        RunConfig(sim_params=("BATT_CAPACITY",))
    with pytest.raises(ConfigError, match="with --vehicles"):
        RunConfig(sim_params=(SMALL,), vehicles=("udpout:127.0.0.1:14550",))


def test_a_pack_too_low_for_an_episode_is_said_and_waited_past(fleet_factory):
    """The ground crew first fits a pack at 65 % (about 44 kJ, short of one episode and the
    reserve), then a full one: the twin says so, and takes off only on the full one."""
    fleet = fleet_factory(1, "--lockstep", "--param", SMALL + ",SIM_BATT_SWAP_S=0")
    lines: list[str] = []
    u = PhysicalUAVs(load("paper"), 1, 1, fleet.urls, fleet.clock_url, swap_s=60, say=lines.append)
    conn = mavutil.mavlink_connection(fleet.urls[0], source_system=250, source_component=190, dialect="ardupilotmega")
    acks: list[int] = []

    def crew():
        while not any("waiting for a new pack" in x for x in lines):
            time.sleep(0.05)
        # one try each, waited for: a retry after a late ACK met a vehicle that the twin had
        # already armed on the new pack, and was DENIED (1 run in about 8 under load)
        acks.append(command(conn, m.MAV_CMD_BATTERY_RESET, 0, 65, tries=1, timeout=5.0).result)
        while not any("the new pack at" in x for x in lines):
            time.sleep(0.05)
        acks.append(command(conn, m.MAV_CMD_BATTERY_RESET, 0, 100, tries=1, timeout=5.0).result)

    try:
        u.home()
        _fly_episode(u)
        helper = threading.Thread(target=crew, daemon=True)
        helper.start()
        u.home()
        helper.join(10)
        assert not helper.is_alive() and acks == [m.MAV_RESULT_ACCEPTED] * 2
        short = [x for x in lines if "the new pack at" in x]
        assert short and "below the" in short[0] and "waiting for another" in short[0]
        assert u.fleet.packs == [2] and u.fleet.pack_left_j()[0] > 0.9 * 68e3
    finally:
        conn.close()
        u.close()


def test_a_full_pack_that_cannot_fly_an_episode_stops_the_swap_with_a_line_that_says_so():
    """No swap can help where a full pack holds less than an episode and the reserve: the wait
    ends at the first full pack, not at the swap's timeout."""
    from mavtwin.twin.pack_swaps import SwapNeverCame
    lines: list[str] = []
    u = PhysicalUAVs(load("paper"), 1, 1, sim_params=(SMALL, "SIM_BATT_SWAP_S=1"), say=lines.append, swap_s=600)
    try:
        u.home()
        t0 = time.monotonic()
        with pytest.raises(SwapNeverCame, match=r"a full pack holds 6\d\.\d kJ, below the 200\.0 kJ .* fit a larger pack"):
            u.fleet.swap_packs([0], [200e3], 600, say=lines.append)
        assert time.monotonic() - t0 < 120 and any("waiting for a new pack" in x for x in lines)
    finally:
        u.close()


def test_the_simulators_ground_crew_swaps_only_a_flown_pack_after_its_wait():
    v = Vehicle(1, params={"SIM_BATT_SWAP_S": 5})
    run(VehicleSession(name="uav0"), v, 40)  # boot, bring-up, takeoff: flown
    charge = v.battery.charge_mah
    assert charge > 0 and v.crew.flown
    from sim_vehicles.ground_crew import GroundCrew
    crew = GroundCrew()
    assert not crew.watch(5, False, False, 0) and crew.next_us(5) == float("inf")  # never flown: never swapped (not at boot)
    assert not crew.watch(5, True, True, 1_000_000)  # flying
    assert not crew.watch(5, False, False, 2_000_000) and crew.next_us(5) == 7_000_000  # landed, disarmed: the wait starts
    assert not crew.watch(5, False, False, 6_999_999) and crew.watch(5, False, False, 7_000_000)
    assert not crew.watch(5, False, False, 20_000_000)  # once a flight
    assert not GroundCrew(flown=True).watch(0, False, False, 10**9)  # SIM_BATT_SWAP_S 0: never
