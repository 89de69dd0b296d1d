"""Fleets past the paper's M = 4: per-UAV headings end to end, so the factored head trains at
M = 16; the joint head keeps its cap, and says why."""


import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from mavtwin.agent.dqn import DQNConfig, train
from mavtwin.agent.qnet import QNet
from mavtwin.envs.mixed_fleet import MixedFleetEnv
from mavtwin.errors import ConfigError
from mavtwin.model.baselines import random_return
from mavtwin.model.scenario import load

M16 = "paper-m16"
M32 = "paper-m32"


def test_m16_factored_head_trains_and_beats_random():
    sc = load(M16)
    assert sc.uavs.count == 16
    res = train(DQNConfig(scenario=M16, steps=64_000, n_envs=128, physical=16, delta=0.0, mavlink_worlds=0, select_every=0))
    assert res.qnet.head == "factored" and res.qnet(torch.zeros(1, 32)).shape == (1, 16, 4)
    assert res.physical_return > random_return(sc, 64) + 0.01 * res.bound_return, (res.share_of_bound, random_return(sc, 64) / res.bound_return)


def test_m32_builds_and_trains():
    res = train(DQNConfig(scenario=M32, steps=12_800, n_envs=64, physical=32, delta=0.0, mavlink_worlds=0, select_every=0,
                          learning_starts=2_048))
    assert res.qnet(torch.zeros(1, 64)).shape == (1, 32, 4) and res.history and np.isfinite(res.physical_return)
    assert 0.5 < res.share_of_bound < 1.0


def test_joint_head_keeps_its_cap_with_the_reason():
    with pytest.raises(ConfigError, match=r"joint.*4\^M outputs.*M = 16.*factored"):
        QNet(32, 16, "joint")
    with pytest.raises(ConfigError, match="joint"):
        train(DQNConfig(scenario=M16, head="joint", steps=1000, n_envs=8, learning_starts=256, mavlink_worlds=0))


def test_the_gymnasium_env_takes_headings_past_m8():
    env = MixedFleetEnv(M16, physical=0, delta=0.8)
    assert env.actions == "headings" and env.action_space.shape == (16,)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.ones(16, dtype=np.int64))
    assert np.isfinite(r) and info["uav_rates"].shape == (16,)
    with pytest.raises(ValueError, match="16 headings"):
        env.step(np.full(16, 4))
    with pytest.raises(ValueError, match="16 headings"):
        env.step(3)
