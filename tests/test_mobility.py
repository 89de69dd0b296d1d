"""Users who move (``[users.mobility]``, ``mavtwin/model/mobility.py``): random-waypoint paths
that keep to the area and the walking speed, seeded by the episode; rewards taken with the
users where each slot ends; a twin that knows them only from the episode's start rating its
virtual UAVs there; and no static bound set against what moving users earn."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.dqn import train
from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.model import channel, mobility
from mavtwin.model.scenario import ScenarioError, load


def _scenario(tmp_path, mob: str, twin: str = "", base: str = "paper"):
    path = tmp_path / "mine.toml"
    path.write_text(f'base = "{base}"\n\n[users.mobility]\n{mob}\n\n[twin]\n{twin}\n')
    return load(path)


def test_random_waypoint_paths_keep_to_the_area_and_the_speed_and_pause():
    xy0 = np.random.default_rng(0).uniform(0, 200, (30, 2))
    p = mobility.paths(xy0, 2.0, 3.0, 7, 0, (200.0, 200.0), 50, 1.0)
    assert p.shape == (51, 30, 2) and np.array_equal(p[0], xy0)
    assert (p >= 0).all() and (p <= 200).all()
    step = np.linalg.norm(np.diff(p, axis=0), axis=-1)
    assert step.max() <= 2.0 + 1e-9 and (step > 1.9).mean() > 0.5  # they walk, at most 2 m a slot
    held = (step[:-3] < 1e-12) & (step[1:-2] < 1e-12) & (step[2:-1] < 1e-12)
    assert held.any()  # a pause of 3 s holds a user 3 slots
    assert np.array_equal(p, mobility.paths(xy0, 2.0, 3.0, 7, 0, (200.0, 200.0), 50, 1.0))
    assert not np.array_equal(p, mobility.paths(xy0, 2.0, 3.0, 7, 1, (200.0, 200.0), 50, 1.0))  # each episode its own


def test_static_users_give_todays_rewards_to_the_bit(tmp_path):
    static, paper = _scenario(tmp_path, 'model = "static"'), load("paper")
    heads = np.random.default_rng(1).integers(0, 4, (6, 4, 4))
    a, b = BatchedMixedFleet(static, 4, physical=1), BatchedMixedFleet(paper, 4, physical=1)
    a.reset(range(4)), b.reset(range(4))
    for h in heads:
        sa, sb = a.step(h), b.step(h)
        assert np.array_equal(sa.reward, sb.reward) and np.array_equal(sa.sum_rate, sb.sum_rate)


def _ends(step, sc, n):
    return step.final_obs.reshape(n, -1, 2) * np.array(sc.size_m)


def test_rewards_take_the_users_where_each_slot_ends(tmp_path):
    sc = _scenario(tmp_path, 'model = "random-waypoint"\nspeed_mps = 3.0')
    env = BatchedMixedFleet(sc, 2, physical=sc.uavs.count, delta=0.0)
    env.reset([0, 1])
    for t, h in enumerate(np.random.default_rng(2).integers(0, 4, (sc.episode.slots + 2, 2, 4))):
        ep, sl = divmod(t, sc.episode.slots)
        s = env.step(h)
        want = channel.sum_rate(channel.rates(_ends(s, sc, 2), mobility.users_at(sc, ep, sl + 1), sc.uavs.height_m, sc.channel))
        assert np.allclose(s.sum_rate, want) and np.array_equal(s.reward, s.sum_rate)
    assert not np.array_equal(mobility.users_at(sc, 0, 5), sc.user_xy())


def test_worlds_at_different_episodes_each_get_their_own_users(tmp_path):
    sc = _scenario(tmp_path, 'model = "random-waypoint"\nspeed_mps = 3.0')
    env = BatchedMixedFleet(sc, 3, physical=sc.uavs.count, delta=0.0)
    env.reset([0, 1, 2])
    env.next_episode(np.array([False, True, True]))
    env.next_episode(np.array([False, False, True]))
    for h in np.random.default_rng(3).integers(0, 4, (4, 3, 4)):
        s = env.step(h)
        for e in range(3):
            users = mobility.users_at(sc, e, int(env.slot[e]))
            assert s.sum_rate[e] == pytest.approx(float(channel.sum_rate_noiseless(_ends(s, sc, 3)[e], users, sc.uavs.height_m, sc.channel)))


def test_a_twin_that_knows_only_the_start_rates_its_virtual_uavs_there(tmp_path):
    sc = _scenario(tmp_path, 'model = "random-waypoint"\nspeed_mps = 3.0\nknown = "episode-start"')
    heads = np.random.default_rng(4).integers(0, 4, (20, 2, 4))
    virtual, real = BatchedMixedFleet(sc, 2, physical=0, delta=0.0), BatchedMixedFleet(sc, 2, physical=4, delta=0.0)
    virtual.reset([0, 1]), real.reset([0, 1])
    for t, h in enumerate(heads):
        sv, sr = virtual.step(h), real.step(h)
        xy, h_m = _ends(sv, sc, 2), sc.uavs.height_m
        assert np.allclose(sv.reward, channel.sum_rate(channel.rates(xy, mobility.users_at(sc, 0, 0), h_m, sc.channel)))
        assert np.allclose(sv.sum_rate, channel.sum_rate(channel.rates(xy, mobility.users_at(sc, 0, t + 1), h_m, sc.channel)))
        assert np.array_equal(sr.reward, sr.sum_rate)  # physical UAVs measure the users where they are
    assert not np.allclose(sv.reward, sv.sum_rate)


@pytest.mark.parametrize("mob, twin, why", [
    ('model = "brownian"', "", "users.mobility.model: must be one of"),
    ('model = "random-waypoint"\nspeed_mps = 0.0', "", "users.mobility.speed_mps: must be positive"),
    ('model = "random-waypoint"\npause_s = -1.0', "", "users.mobility.pause_s: must be >= 0"),
    ('model = "random-waypoint"\nknown = "never"', "", "users.mobility.known: must be one of"),
    ('model = "random-waypoint"\nheading = 3', "", "users.mobility.heading: unknown key"),
    ('model = "random-waypoint"', 'physical_rates = "reported"', "no episode clock"),
    ('model = "random-waypoint"\nknown = "episode-start"', 'noise_model = "reward"', 'set twin.noise_model = "per_pair"'),
])
def test_bad_mobility_is_one_line_that_names_the_key(tmp_path, mob, twin, why):
    with pytest.raises(ScenarioError) as err:
        _scenario(tmp_path, mob, twin)
    assert why in str(err.value) and "\n" not in str(err.value)


def test_mobility_is_a_table_of_users(tmp_path):
    path = tmp_path / "top.toml"
    path.write_text('base = "paper"\n\n[mobility]\nmodel = "random-waypoint"\n')
    with pytest.raises(ScenarioError, match=r"write it as \[users.mobility\]"):
        load(path)


def test_the_moving_world_sets_no_static_bound_against_its_returns(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--scenario", "paper-moving"], capture_output=True, text=True,
                         check=True).stdout
    assert "a reference, not a bound" in out and "not computed: it takes the users to stand still" in out
    cfg = DQNConfig(scenario="paper-moving", physical=4, delta=0.0, n_envs=32, steps=3200, learning_starts=256, batch_size=64,
                    select_every=0)
    res = train(cfg, run_dir=tmp_path / "run")
    import json

    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert res.share_of_bound is None and result["moving"] and result["objective"] == "sum"
    assert 0.7 * result["placement_return"] < result["physical_return"] < 1.1 * result["placement_return"]
