"""The PettingZoo parallel env: PettingZoo's own API, seed and state tests, equality with the single env, MAVLink, bad input."""

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402
from pettingzoo.test.state_test import test_parallel_env as parallel_state_check  # noqa: E402  (renamed: not a test here)
from pettingzoo.utils import parallel_to_aec  # noqa: E402

from mavtwin.envs.mixed_fleet import MixedFleetEnv  # noqa: E402
from mavtwin.envs.parallel import parallel_env  # noqa: E402
from mavtwin.model.scenario import load  # noqa: E402

SLOTS = load("paper").episode.slots
AGENTS = [f"uav_{j}" for j in range(4)]


def test_pettingzoos_own_tests_pass():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # PettingZoo's tests warn where they find a soft fault
        warnings.filterwarnings("ignore", "Observation numpy array is all zeros")  # the hangar is at (0, 0)
        parallel_api_test(parallel_env(physical=2, delta=0.8, backend="ideal"), num_cycles=2 * SLOTS)
        parallel_seed_test(lambda: parallel_env(physical=1, delta=0.8, backend="ideal"), num_cycles=2 * SLOTS)
        parallel_state_check(parallel_env(delta=0.8))
        api_test(parallel_to_aec(parallel_env(delta=0.8, credit="marginal")), num_cycles=2 * SLOTS)
    env = parallel_env()
    assert env.possible_agents == AGENTS and env.metadata["render_modes"] == []  # no render mode: render_test does not apply


@pytest.mark.parametrize("credit", ["shared", "marginal"])
def test_it_gives_the_single_envs_transitions_and_each_agent_its_reward(credit):
    p = parallel_env(physical=1, delta=0.8, backend="ideal", credit=credit)
    s = MixedFleetEnv(physical=1, delta=0.8, backend="ideal", actions="headings", credit=credit)
    po, _ = p.reset(seed=3)
    so, _ = s.reset(seed=3)
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(2 * SLOTS + 5):
        if not p.agents:
            assert p.reset()[0]["uav_0"].tolist() == s.reset()[0].tolist() == [0.0] * 8
        h = rng.integers(0, 4, 4)
        po, pr, pterm, ptrunc, pinfo = p.step({a: int(h[j]) for j, a in enumerate(AGENTS)})
        so, sr, sterm, strunc, sinfo = s.step(h)
        assert (po["uav_0"] == so).all()  # uav_0 sees itself first: the single env's order
        pos = so.reshape(4, 2)
        assert (po["uav_2"] == pos[[2, 0, 1, 3]].ravel()).all()  # each agent: itself, then the others in order
        want = list(sinfo["credit"]) if credit == "marginal" else [sr] * 4
        assert [pr[a] for a in AGENTS] == want
        assert all(v == strunc for v in ptrunc.values()) and not any(pterm.values()) and not sterm
        assert pinfo["uav_1"]["sum_rate"] == sinfo["sum_rate"] and pinfo["uav_1"]["uav_rate"] == sinfo["uav_rates"][1]
        ends += strunc
    assert ends == 2


def test_bad_actions_are_refused_before_the_fleet_moves():
    env = parallel_env(delta=0.8)
    env.reset(seed=0)
    good = dict.fromkeys(AGENTS, 1)
    for bad, word in (({**good, "uav_9": 1}, r"unknown agent\(s\) \['uav_9'\]: the agents are \['uav_0'"),
                      ({"uav_0": 1}, r"missing \['uav_1', 'uav_2', 'uav_3'\]"),
                      ({**good, "uav_3": 4}, "uav_3: a heading is an integer in 0..3"),
                      ({**good, "uav_3": 1.0}, "uav_3: a heading"), ({**good, "uav_1": True}, "uav_1: a heading"),
                      ([1, 1, 1, 1], "actions must be a dict")):
        with pytest.raises(ValueError, match=word):
            env.step(bad)
    *_, infos = env.step(good)
    assert infos["uav_0"]["slot"] == 1  # nothing moved before
    for _ in range(SLOTS - 1):
        env.step(good)
    assert env.agents == []
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({})


def test_physical_uavs_fly_over_mavlink():
    env = parallel_env(physical=2, delta=0.8, launch=True)
    try:
        env.reset(seed=0)
        for _ in range(SLOTS):
            obs, rew, term, trunc, infos = env.step(dict.fromkeys(env.agents, 0))  # all north
        assert all(trunc.values()) and env.agents == []
        assert infos["uav_0"]["traffic_bytes"] > 0 and infos["uav_0"]["energy_j"] > 0
        # the virtual UAVs are where the ideal rule put them; the physical ones near it
        assert obs["uav_2"][1] == 1.0 and obs["uav_0"][1] != 1.0 and abs(obs["uav_0"][1] - 1.0) < 0.01
    finally:
        env.close()
