"""The reproduce's rules, on numbers whose answer is known: the one paired verdict, the
twin's tolerance, the staged design and its snapping, and common random numbers."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.learner import Agent
from mavtwin.agent.seeds import run_seeds
from mavtwin.envs.worlds import MixedWorlds
from mavtwin.experiments import design
from mavtwin.experiments.stats import AGREES, DISAGREES, UNRESOLVED, paired
from mavtwin.experiments.tolerance import crossing, relative_noise, tolerance
from mavtwin.model.scenario import load


def test_the_verdict_follows_the_paired_interval():
    base = np.array([10.0, 11.0, 9.0, 10.5, 9.5, 10.2, 9.8, 10.1, 9.9, 10.0])
    shift = base - np.array([1.0, 1.2, 0.8, 1.1, 0.9, 1.0, 1.05, 0.95, 1.0, 1.0])  # a lower by ~1, every seed
    assert paired(base, shift, +1).verdict == AGREES
    assert paired(base, shift, -1).verdict == DISAGREES
    noisy = base + np.array([3, -3, 2, -2, 1, -1, 0.5, -0.5, 0.2, -0.1])
    p = paired(base, noisy, +1)
    assert p.verdict == UNRESOLVED and p.lo < 0 < p.hi
    # the detectable effect: (t95 + t80) sd / sqrt(n), with 9 degrees of freedom
    d = base - noisy
    assert p.mde == pytest.approx((2.262 + 0.883) * d.std(ddof=1) / math.sqrt(10))
    assert "smallest effect 10 seeds detect" in p.text()
    # pairing matters: the same values, judged unpaired, would not separate
    spread = np.array([0.0, 5.0, 10.0, 15.0, 20.0])
    assert paired(spread + 1.0, spread, +1).verdict == AGREES
    # a smoke test resolves nothing, whatever its interval says
    assert paired(base, shift, +1, resolve=False).verdict == UNRESOLVED


def test_the_tolerance_is_where_the_drop_first_reaches_the_level():
    deltas = [1.0, 10.0, 100.0, 1000.0]
    assert crossing(deltas, [0.0, 0.005, 0.015, 0.10], 0.01) == pytest.approx(10 ** 1.5)  # halfway in log delta
    assert crossing(deltas, [0.02, 0.03, 0.04, 0.05], 0.01) == 1.0
    assert crossing(deltas, [0.0, 0.0, 0.001, 0.002], 0.01) == math.inf
    rng = np.random.default_rng(0)
    base = 1000 + rng.normal(0, 2, 10)
    runs = np.array([base * (1 - f) + rng.normal(0, 2, 10) for f in (0.0, 0.005, 0.02, 0.1)])
    t = tolerance(deltas, base, runs, 0.01, n_boot=500)
    assert t["reached"] and t["lo"] <= t["delta"] <= t["hi"] and 10 < t["delta"] < 100
    never = tolerance(deltas, base, runs * 0 + base, 0.01, n_boot=200)
    assert not never["reached"] and never["hi"] == math.inf
    assert relative_noise(0.8, 21.0) == pytest.approx(math.sqrt(0.8) / 21.0)  # ~4 % of a user's rate
    assert relative_noise(100.0, 2000.0, 4) == pytest.approx(20.0 / 2000.0)


def test_the_design_stages_and_the_snapped_choices():
    plan = design.FULL
    pts = design.first_stage(4, plan)
    assert pts[0] == (4, 0.0, design.PER_PAIR) and len(pts) == len(set(pts))
    assert {(0, d, design.REWARD) for d in plan.reward_deltas} <= set(pts)
    assert {(k, 0.8, design.PER_PAIR) for k in range(4)} <= set(pts)
    assert len(plan.seeds) >= 10 and plan.per_pair_deltas[0] == 0.1 and plan.per_pair_deltas[-1] >= 1000
    d2, second = design.second_stage(4, plan, 950.0)
    assert d2 == 8e4 and second == [(k, 8e4, design.PER_PAIR) for k in (1, 2, 3)]
    assert design.second_stage(4, plan, math.inf)[0] == plan.per_pair_deltas[-1]
    assert design.snap(0, 3660.0, 4, 4) == (0, 3162.0, design.PER_PAIR)
    assert design.snap(4, 3.0, 4, 4) == (4, 0.0, design.PER_PAIR)
    assert not design.QUICK.resolve
    with pytest.raises(ValueError, match="at least 2 distinct seeds"):
        design.Plan(100, (0,), 8, (0.8,), (0.1,))
    with pytest.raises(ValueError, match="factors must include 1"):
        design.Plan(100, (0, 1), 8, (0.8,), (0.1,), factors=(2.0,))


def test_configurations_under_one_seed_share_their_random_numbers():
    sc = load("paper")
    a = DQNConfig(physical=0, delta=800.0, seed=3, n_envs=8)
    b = DQNConfig(physical=4, delta=0.0, seed=3, n_envs=8)
    qa, qb = Agent(a, sc), Agent(b, sc)
    for pa, pb in zip(qa.qnet.parameters(), qb.qnet.parameters()):
        assert torch.equal(pa, pb)  # the same initialisation
    obs = torch.zeros(8, 8)
    assert np.array_equal(qa.act(obs, 1.0), qb.act(obs, 1.0))  # the same exploration stream
    wa = MixedWorlds(sc, 8, physical=0, delta=800.0)
    wb = MixedWorlds(sc, 8, physical=4, delta=0.0)
    seeds = run_seeds(3, 8).worlds  # what train() resets with
    wa.reset(seeds)
    wb.reset(seeds)
    assert np.array_equal(wa.core.keys, wb.core.keys)  # the same noise key
    fresh = Agent(DQNConfig(seed=3, n_envs=8), sc).act(obs, 1.0)
    assert not np.array_equal(Agent(DQNConfig(seed=4, n_envs=8), sc).act(obs, 1.0), fresh)  # another seed, another stream


def test_a_sparse_grid_keeps_the_ends_and_the_papers_delta_and_every_seed():
    from mavtwin.experiments.reproduce import Overrides

    full, sparse = design.FULL, Overrides(sparse=True).apply(design.FULL)
    assert sparse.seeds == full.seeds and sparse.steps == full.steps
    assert sparse.per_pair_deltas == (0.1, 0.8, 80.0, 8e4)
    assert sparse.reward_deltas == (0.1, 8e4, 8e6)
    assert set(sparse.per_pair_deltas) <= set(full.per_pair_deltas) and set(sparse.reward_deltas) <= set(full.reward_deltas)
    assert len(design.first_stage(4, sparse)) == 11 < len(design.first_stage(4, full)) == 17


def test_kept_runs_without_a_physical_space_curve_are_set_aside_and_trained_again(tmp_path):
    import json

    from mavtwin.agent.seeds import SEED_STREAM
    from mavtwin.experiments.measurements import Measurements
    from mavtwin.experiments.sweep import CURVE_BASIS

    plan = design.QUICK
    good = {"physical": 4, "delta": 0.0, "seed": 0, "steps": plan.steps, "n_envs": plan.n_envs, "curve_basis": CURVE_BASIS,
            "seed_stream": SEED_STREAM}
    old = {**good, "seed": 1}
    del old["curve_basis"]  # a run from before the curves had one basis: its curve is the training return
    arithmetic = {**good, "seed": 2}
    del arithmetic["seed_stream"]  # a run whose seed drew its numbers by the arithmetic rule of before
    (tmp_path / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in (good, old, arithmetic)))
    said = []
    runs = Measurements(tmp_path, plan, "paper", 1, None, said.append)
    assert runs.kept == 1 and any("2 runs in" in s and "runs.stale.jsonl" in s for s in said)
    stale = [json.loads(ln) for ln in (tmp_path / "runs.stale.jsonl").read_text().splitlines()]
    assert stale == [old, arithmetic]  # set aside, not lost
    assert [json.loads(ln) for ln in (tmp_path / "runs.jsonl").read_text().splitlines()] == [good]


def test_a_preset_that_credits_each_uav_runs_reward_noise_on_the_shared_sum():
    """best-m4 learns from each UAV's marginal gain, which noise on the reward (eq. 5) does not
    define: its reward-noise runs learn from the shared sum rate, and every other field stays."""
    from mavtwin.experiments.sweep import RunSpec, run_one

    r = run_one(RunSpec(0, 8e4, 0, 1280, 64, noise_model="reward", preset="best-m4"))
    assert r["noise_model"] == "reward" and r["credit"] == "shared" and len(r["curve"]) >= 2 and r["curve_basis"] == "physical"
    assert run_one(RunSpec(0, 0.8, 0, 1280, 64, preset="best-m4"))["credit"] == "marginal"


def test_the_default_plan_is_fp32_on_paper_alone_and_a_flag_still_overrides_it():
    from mavtwin.experiments.reproduce import Overrides

    assert design.full_plan("paper") == replace(design.FULL, precision="fp32")
    assert design.full_plan("paper-urban") is design.FULL and design.FULL.precision == "auto"
    assert Overrides(precision="bf16").apply(design.full_plan("paper")).precision == "bf16"
