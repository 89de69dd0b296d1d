"""The Gymnasium vector env: make_vec, SAME_STEP autoreset, equality with N single envs, MAVLink worlds, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from env_equality import first_difference, same
from gymnasium.vector import AutoresetMode

import mavtwin  # noqa: F401  (registers the env and its vector entry point)
from mavtwin.envs.vector import MixedFleetVectorEnv
from mavtwin.model.scenario import load

SC = load("paper")
SLOTS = SC.episode.slots


def pair(n: int, **kw):
    """The vector env, and Gymnasium's SyncVectorEnv of n single envs in the same autoreset mode."""
    vec = gym.make_vec("mavtwin/MixedFleet-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec("mavtwin/MixedFleet-v0", num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP}, **kw)
    return vec, sync


@pytest.mark.parametrize("kw", [
    {"physical": 2, "delta": 0.8},
    {"physical": 1, "delta": 0.8, "noise_model": "reward"},
    {"physical": 0, "delta": 1.5, "actions": "headings", "credit": "marginal"},
], ids=["joint", "reward-noise", "headings-marginal"])
def test_its_worlds_give_exactly_the_transitions_of_single_envs(kw):
    n = 5
    vec, sync = pair(n, backend="ideal", **kw)
    assert isinstance(vec.unwrapped, MixedFleetVectorEnv) and isinstance(vec, gym.vector.VectorEnv)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert vec.action_space == sync.action_space and vec.observation_space == sync.observation_space
    assert vec.single_action_space == sync.single_action_space
    a, b = vec.reset(seed=7), sync.reset(seed=7)
    assert same(a, b), first_difference(a, b)
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(2 * SLOTS + 13):  # crosses two autoresets
        act = vec.action_space.sample() if t % 2 else rng.integers(0, 4, vec.action_space.shape)
        x, y = vec.step(act), sync.step(act)
        assert same(x, y), f"step {t}: " + first_difference(x, y)
        ends += int(x[3].any())
        if x[3].any():
            assert x[3].all() and x[4]["_final_obs"].all() and x[4]["final_info"]["slot"].tolist() == [SLOTS] * n
            assert (x[0] == 0).all()  # the new episodes' first observations: every UAV at the hangar
    assert ends == 2
    a, b = vec.reset(), sync.reset()  # no seed: the next episode of the same streams
    assert same(a, b)
    x, y = vec.step(np.zeros(vec.action_space.shape, dtype=np.int64)), sync.step(np.zeros(vec.action_space.shape, dtype=np.int64))
    assert same(x, y), first_difference(x, y)
    vec.close(), sync.close()


def test_seeds_per_world_and_the_worlds_differ():
    vec = MixedFleetVectorEnv(3, physical=1, delta=0.8, backend="ideal")
    vec.reset(seed=[4, 4, 9])
    _, r, *_ = vec.step(np.array([17, 17, 17]))
    assert r[0] == r[1] != r[2]
    with pytest.raises(ValueError, match="list of num_envs=3 ints"):
        vec.reset(seed=[1, 2])


def test_a_world_scenario_shares_one_twin_model_and_matches_until_it_refits():
    sc = "paper-shadowed"  # the physical UAVs report rates the twin calibrates on
    n = 3
    vec, sync = pair(n, scenario=sc, physical=2, delta=0.8, backend="ideal")
    assert same(vec.reset(seed=2), sync.reset(seed=2))
    for t in range(SLOTS - 1):  # the first episode, before the shared model is refitted
        act = vec.action_space.sample()
        x, y = vec.step(act), sync.step(act)
        assert same(x, y), f"step {t}: " + first_difference(x, y)
    x = vec.step(vec.action_space.sample())
    assert x[3].all() and np.isfinite(x[4]["final_info"]["twin_residual_var"]).all()
    vec.close(), sync.close()


def test_gymnasiums_vector_wrappers_read_its_episodes():
    env = gym.wrappers.vector.RecordEpisodeStatistics(gym.make_vec("mavtwin/MixedFleet-v0", num_envs=4, delta=0.8))
    env.reset(seed=0)
    total = np.zeros(4)
    for _ in range(SLOTS):
        _, r, _, trunc, info = env.step(env.action_space.sample())
        total += r
    assert trunc.all() and info["_episode"].all()
    assert np.allclose(info["episode"]["r"], total) and (info["episode"]["l"] == SLOTS).all()
    env.close()


def test_bad_input_is_refused_and_leaves_no_world_half_stepped():
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="num_envs"):
            MixedFleetVectorEnv(bad)
    with pytest.raises(ValueError, match="mavlink_worlds"):
        MixedFleetVectorEnv(4, physical=1, launch=True, mavlink_worlds=5)
    with pytest.raises(ValueError, match="need vehicles"):
        MixedFleetVectorEnv(4, physical=1)
    with pytest.raises(ValueError, match="credit"):
        MixedFleetVectorEnv(4, credit="selfish")
    vec = MixedFleetVectorEnv(4, physical=1, delta=0.8, backend="ideal")
    vec.reset(seed=1)
    for bad, word in ((np.zeros(3, dtype=np.int64), r"shape \(4,\)"), (np.zeros((4, 4), dtype=np.int64), r"shape \(4,\)"),
                      (np.full(4, 1.0), "dtype float64"), (np.array([0, 1, 2, 256]), r"\[0, 256\)"),
                      (np.array([0, -1, 2, 3]), "range"), ("north", "integers")):
        with pytest.raises(ValueError, match=word):
            vec.step(bad)
    *_, info = vec.step(np.array([1, 2, 3, 4]))
    assert (info["slot"] == 1).all()  # the refused steps moved nothing
    heads = MixedFleetVectorEnv(2, actions="headings", backend="ideal")
    heads.reset(seed=0)
    with pytest.raises(ValueError, match=r"one heading per UAV and world: integers in 0..3, shape \(2, 4\)"):
        heads.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.ones(4, dtype=bool)})


def test_the_first_worlds_fly_mavlink_vehicles():
    n, w = 3, 2
    vec = MixedFleetVectorEnv(n, physical=1, delta=0.8, launch=True, mavlink_worlds=w)
    try:
        assert len(vec.fleet.fleet.sessions) == w  # K = 1 vehicle per MAVLink world
        obs, info = vec.reset(seed=0)
        assert (info["traffic_bytes"][:w] > 0).all() and info["traffic_bytes"][w] == 0  # bring-up and homing, priced
        east = 1 * 4**0  # UAV 0 east, the others north
        for _ in range(SLOTS):
            obs, r, term, trunc, info = vec.step(np.full(n, east))
        assert trunc.all() and not term.any()
        final = np.stack(info["final_obs"])
        # the in-process world's physical UAV is where the ideal rule put it (the east edge);
        # the MAVLink ones where their telemetry says they got to: past it by the metre or so
        # a vehicle's braking takes
        assert final[2, 0] == 1.0 and np.abs(final[:w, 0] - 1.0).max() * SC.size_m[0] < 2.0 and (final[:w, 0] != 1.0).all()
        assert (info["final_info"]["energy_j"][:w] > 0).all() and info["final_info"]["energy_j"][w] == 0
        assert (obs == 0).all()  # flown home before the step returned: the new episodes start at the hangar
        before = info["traffic_bytes"].copy()
        vec.step(np.full(n, east))
        assert (vec.worlds.totals_by_world()[0][:w] > before[:w]).all()
    finally:
        vec.close()


def test_the_extras_load_only_where_asked_for():
    import subprocess
    import sys

    code = ("import sys, gymnasium as gym, mavtwin; e = gym.make_vec('mavtwin/MixedFleet-v0', num_envs=2); e.reset(seed=0); "
            "print(sorted(m for m in ('pettingzoo', 'stable_baselines3') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stderr
