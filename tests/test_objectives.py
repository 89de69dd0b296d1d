"""What the agent maximises (``mavtwin/model/objectives.py`` and the core that applies it): the
weighted sum rate, proportional fair and the worst user, each a per-slot increment whose
episode sum is T x its objective of the users' mean rates; the paper's reward to the bit
where every weight is 1; and the runs and reports that say which objective they are on."""

from __future__ import annotations

import numpy as np
import pytest

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.dqn import train
from mavtwin.envs.batched import EPISODE_STRIDE, BatchedMixedFleet
from mavtwin.errors import ConfigError
from mavtwin.evaluation.report import write_report
from mavtwin.model import channel, fairness, objectives
from mavtwin.model.rewards import slot_rewards
from mavtwin.model.scenario import OBJECTIVES, ScenarioError, load

SLOTS = 50


def _scenario(tmp_path, reward: str = "", weights: list[float] | None = None, twin: str = ""):
    rows = [(20.0 + 37.0 * i % 180, 15.0 + 53.0 * i % 170) for i in range(12)]
    w = weights or [1.0] * len(rows)
    (tmp_path / "users.csv").write_text("x_m,y_m,weight\n" + "".join(f"{x},{y},{k}\n" for (x, y), k in zip(rows, w)))
    path = tmp_path / "mine.toml"
    path.write_text(f'base = "paper"\n\n[users]\npositions = "users.csv"\n\n[reward]\n{reward}\n\n[twin]\n{twin}\n')
    return load(path)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_each_increment_sums_over_an_episode_to_t_times_its_objective(objective):
    rng = np.random.default_rng(3)
    rates, w = rng.random((SLOTS, 4, 9)) * 5, rng.uniform(0.5, 3.0, 9)
    cum, total = np.zeros((4, 9)), np.zeros(4)
    for t in range(SLOTS):
        inc, cum = objectives.increment(objective, rates[t], cum, w, SLOTS, 0.01)
        total += inc
    want = [SLOTS * objectives.episode_value(objective, rates[:, e].mean(0), w, 0.01) for e in range(4)]
    assert np.allclose(total, want, rtol=1e-12)


def test_unit_weights_in_a_file_give_the_papers_reward_to_the_bit(tmp_path):
    sc = _scenario(tmp_path)  # a weight column of 1s: the paper's reward, not a weighted one
    assert sc.plain_reward and sc.user_weights() is None
    assert not _scenario(tmp_path, weights=[1.0] * 11 + [2.0]).plain_reward
    env = BatchedMixedFleet(sc, 8, physical=1, delta=0.8)
    env.reset(range(8))
    for h in np.random.default_rng(0).integers(0, 4, (5, 8, sc.uavs.count)):
        counters = env.episode * EPISODE_STRIDE + env.slot.astype(np.uint64)
        env.intend(h)
        want = slot_rewards(env._intended, env.users, sc, env.virtual, 0.8, "per_pair", env.keys, counters)
        s = env.commit()
        assert np.array_equal(s.reward, want.train) and np.array_equal(s.objective, want.sum_rate)


def test_the_weighted_sum_weighs_each_users_best_rate(tmp_path):
    w = [float(1 + i % 3) for i in range(12)]
    sc = _scenario(tmp_path, weights=w)
    env = BatchedMixedFleet(sc, 3, physical=sc.uavs.count, delta=0.0)
    env.reset([0, 1, 2])
    for h in np.random.default_rng(1).integers(0, 4, (6, 3, sc.uavs.count)):
        s = env.step(h)
        best = channel.rates(s.final_obs.reshape(3, -1, 2) * np.array(sc.size_m), sc.user_xy(), sc.uavs.height_m, sc.channel).max(-1)
        assert np.allclose(s.objective, best @ np.array(w)) and np.allclose(s.reward, s.objective)
        assert np.allclose(s.sum_rate, best.sum(-1))  # R stays the unweighted sum


@pytest.mark.parametrize("objective", ["proportional-fair", "worst-user"])
def test_a_fair_episode_returns_t_times_its_objective_of_the_users_means(tmp_path, objective):
    sc = _scenario(tmp_path, f'objective = "{objective}"')
    env = BatchedMixedFleet(sc, 2, physical=sc.uavs.count, delta=0.0)
    env.reset([5, 6])
    ret, rates = np.zeros(2), []
    for h in np.random.default_rng(2).integers(0, 4, (SLOTS, 2, sc.uavs.count)):
        s = env.step(h)
        ret += s.objective
        rates.append(channel.rates(s.final_obs.reshape(2, -1, 2) * np.array(sc.size_m), sc.user_xy(), sc.uavs.height_m, sc.channel))
    assert s.truncated.all() and not env.cum.any()  # the episode's end starts the next from nothing
    r = np.array(rates)  # (slots, E, N, M)
    for e in range(2):
        want = SLOTS * objectives.episode_value(objective, fairness.user_means(r[:, e]), None, sc.reward.rate_floor)
        assert ret[e] == pytest.approx(want, rel=1e-9)


def test_the_fair_state_survives_a_checkpoint(tmp_path):
    sc = _scenario(tmp_path, 'objective = "proportional-fair"')
    a, b = BatchedMixedFleet(sc, 2, physical=1), BatchedMixedFleet(sc, 2, physical=1)
    a.reset([0, 1])
    heads = np.random.default_rng(4).integers(0, 4, (8, 2, sc.uavs.count))
    for h in heads[:4]:
        a.step(h)
    b.load_state(a.state())
    for h in heads[4:]:
        assert np.array_equal(a.step(h).reward, b.step(h).reward)


@pytest.mark.parametrize("reward, twin, why", [
    ('objective = "max-min"', "", "reward.objective: must be one of"),
    ('objective = "proportional-fair"\nrate_floor = 0.0', "", "reward.rate_floor: must be > 0"),
    ('objective = "worst-user"', 'noise_model = "reward"', 'set twin.noise_model = "per_pair"'),
])
def test_a_bad_objective_is_one_line_that_names_the_key(tmp_path, reward, twin, why):
    with pytest.raises(ScenarioError) as err:
        _scenario(tmp_path, reward, twin=twin)
    assert why in str(err.value) and "\n" not in str(err.value)


def test_marginal_credit_refuses_an_objective_it_cannot_split(tmp_path):
    sc = _scenario(tmp_path, 'objective = "worst-user"')
    with pytest.raises(ConfigError, match="marginal credit splits the unweighted sum rate"):
        BatchedMixedFleet(sc, 2, physical=0, marginal=True)


def test_a_fair_run_says_its_objective_and_sets_no_sum_rate_bound_against_it(tmp_path):
    sc_path = tmp_path / "pf.toml"
    sc_path.write_text('base = "paper"\n\n[reward]\nobjective = "proportional-fair"\n')
    cfg = DQNConfig(scenario=str(sc_path), physical=0, n_envs=32, steps=3200, learning_starts=256, batch_size=64, select_every=0)
    res = train(cfg, run_dir=tmp_path / "run")
    assert res.bound_return is None and res.share_of_bound is None
    import json

    out = json.loads((tmp_path / "run" / "result.json").read_text())
    assert out["objective"] == "proportional-fair" and out["bound_return"] is None and out["share_of_bound"] is None
    assert 0.5 * out["placement_return"] < out["physical_return"] < 1.2 * out["placement_return"]
    text = write_report(tmp_path / "run").read_text()
    assert "| policy | episode J | against the reference |" in text and "share of bound" not in text
    assert "heuristic" in text and "bound nothing here" in text  # said, not tabled
