"""The SB3 VecEnv over the batched worlds: the same data as SB3's DummyVecEnv of single envs, and SB3's DQN on it."""

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv  # noqa: E402

import mavtwin  # noqa: E402, F401  (registers the env)
from mavtwin.envs.sb3_vec import make_sb3_vec_env  # noqa: E402

KW = {"physical": 2, "delta": 0.8, "backend": "ideal"}


def test_it_gives_what_dummy_vec_env_gives():
    n = 4
    ours = make_sb3_vec_env(n, **KW)
    theirs = DummyVecEnv([lambda: gym.make("mavtwin/MixedFleet-v0", **KW) for _ in range(n)])
    assert isinstance(ours, VecEnv) and ours.observation_space == theirs.observation_space and ours.action_space == theirs.action_space
    ours.seed(5), theirs.seed(5)
    assert (ours.reset() == theirs.reset()).all()
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(110):
        act = rng.integers(0, 256, n)
        (oa, ra, da, ia), (ob, rb, db, ib) = ours.step(act), theirs.step(act)
        assert (oa == ob).all() and ra.dtype == rb.dtype == np.float32 and (ra == rb).all() and (da == db).all()
        for x, y in zip(ia, ib):
            assert x["sum_rate"] == y["sum_rate"] and x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
            assert ("terminal_observation" in x) == ("terminal_observation" in y)
            if "terminal_observation" in x:
                assert (x["terminal_observation"] == y["terminal_observation"]).all()
        ends += int(da.any())
    assert ends == 2
    assert ours.get_attr("physical") == [2] * n and ours.env_is_wrapped(gym.Wrapper) == [False] * n
    ours.close(), theirs.close()


def test_sb3_dqn_trains_over_128_batched_worlds():
    env = make_sb3_vec_env(128, **KW)
    model = sb3.DQN("MlpPolicy", env, learning_starts=512, buffer_size=5_000, train_freq=1, gradient_steps=1, seed=0, verbose=0)
    model.learn(128 * 20)
    assert model.num_timesteps == 128 * 20  # 20 calls, 128 worlds each
    with pytest.raises(ValueError, match=r"shape \(128,\)"):
        env.step(np.zeros(3, dtype=np.int64))
    env.close()
