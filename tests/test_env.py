"""The Gymnasium env: API compliance, episode semantics, batched == single, interoperability."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mavtwin  # noqa: F401  (registers the env)
from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.envs.mixed_fleet import MixedFleetEnv
from mavtwin.model import motion
from mavtwin.model.scenario import load

SC = load("paper")


def test_check_env_and_registration():
    env = gym.make("mavtwin/MixedFleet-v0")
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.n == 256
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (8,)
    env.close()


def test_episode_is_truncated_never_terminated():
    env = MixedFleetEnv()
    obs, info = env.reset(seed=0)
    assert (obs == 0).all()  # every UAV at the hangar corner
    for t in range(SC.episode.slots):
        obs, r, term, trunc, info = env.step(int(env.action_space.sample()))
        assert not term and trunc == (t == SC.episode.slots - 1)
        assert info["slot"] == t + 1 and np.isfinite(r) and env.observation_space.contains(obs)
    for bad in (-1, 256, 3.5, "north"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)


@pytest.mark.parametrize("model", ["per_pair", "reward"])
def test_batched_equals_single_for_same_seeds(model):
    seeds = [11, 12, 13]
    rng = np.random.default_rng(5)
    steps = 2 * SC.episode.slots + 7  # crosses two auto-resets
    actions = rng.integers(0, 256, (steps, len(seeds)))
    batch = BatchedMixedFleet(SC, len(seeds), physical=1, delta=0.8, noise_model=model)
    b_obs = [batch.reset(seeds)]
    b_rew, b_sum = [], []
    for a in actions:
        out = batch.step(motion.decode(a, SC.uavs.count))
        b_obs.append(out.final_obs)
        b_rew.append(out.reward)
        b_sum.append(out.sum_rate)
    for e, seed in enumerate(seeds):
        env = MixedFleetEnv(physical=1, delta=0.8, noise_model=model, backend="ideal")
        obs, _ = env.reset(seed=seed)
        assert (obs == b_obs[0][e]).all()
        for t, a in enumerate(actions[:, e]):
            obs, r, _, trunc, info = env.step(int(a))
            assert (obs == b_obs[t + 1][e]).all()
            assert r == b_rew[t][e] and info["sum_rate"] == b_sum[t][e]
            if trunc:
                env.reset()  # next episode of the same stream, as the batch auto-resets


def test_noise_differs_by_seed_and_is_zero_in_physical_space_core():
    a, b = MixedFleetEnv(delta=0.8), MixedFleetEnv(delta=0.8)
    a.reset(seed=1)
    b.reset(seed=2)
    ra, rb = a.step(5)[1], b.step(5)[1]
    assert ra != rb
    quiet = MixedFleetEnv(delta=0.0)
    quiet.reset(seed=1)
    _, r, _, _, info = quiet.step(5)
    assert r == info["sum_rate"]


def test_bad_configuration_errors():
    with pytest.raises(ValueError, match="physical must be in"):
        MixedFleetEnv(physical=9)
    with pytest.raises(ValueError, match="need vehicles"):
        MixedFleetEnv(physical=2)
    with pytest.raises(ValueError, match="delta"):
        MixedFleetEnv(delta=-1.0)
    with pytest.raises(ValueError, match="bad vehicle URL"):
        MixedFleetEnv(physical=1, vehicles=["serial:/dev/null"])


def test_stable_baselines3_dqn_runs_unchanged():
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("mavtwin/MixedFleet-v0")
    model = sb3.DQN("MlpPolicy", env, learning_starts=50, buffer_size=1000, seed=0, verbose=0)
    model.learn(total_timesteps=300)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(int(action))
