"""A run's random streams come from SeedSequence(seed): one child per stream, fixed by the
seed alone, never the judge's episodes, and drawn apart from each other."""

import numpy as np
import torch

from mavtwin.agent.config import DQNConfig
from mavtwin.agent.learner import Agent
from mavtwin.agent.seeds import run_seeds
from mavtwin.agent.selection import SnapshotSelector
from mavtwin.model.scenario import load


def test_a_seed_names_every_stream_and_another_seed_changes_each_of_them():
    a, again, b = run_seeds(3, 128, 8), run_seeds(3, 128, 8), run_seeds(4, 128, 8)
    assert np.array_equal(a.worlds, again.worlds) and np.array_equal(a.selection, again.selection)
    assert (a.network, a.replay) == (again.network, again.replay)
    assert a.network != b.network and a.replay != b.replay and a.network != a.replay
    assert not np.intersect1d(a.worlds, b.worlds).size and not np.intersect1d(a.worlds, a.selection).size
    assert np.random.default_rng(a.exploration).random() != np.random.default_rng(b.exploration).random()


def test_episode_seeds_are_distinct_int64_and_never_the_judges_episodes():
    s = run_seeds(0, 4096, 2000)  # past the 1000 selection episodes where the old arithmetic collided
    for seeds in (s.worlds, s.selection):
        assert seeds.dtype == np.int64 and len(np.unique(seeds)) == len(seeds) and seeds.min() > 10**6
    # a world's seed does not hang on how many worlds there are: world i is the same in a smaller run
    assert np.array_equal(run_seeds(0, 16).worlds, s.worlds[:16])


def test_the_learner_and_the_selector_draw_from_their_own_children():
    sc = load("paper")
    cfg = DQNConfig(seed=5, n_envs=8, select_episodes=4)
    seeds = run_seeds(5, 8, 4)
    agent = Agent(cfg, sc)
    torch.manual_seed(seeds.network)
    from mavtwin.agent.qnet import build

    assert all(torch.equal(p, q) for p, q in zip(agent.qnet.parameters(), build(cfg, sc).parameters()))
    assert torch.equal(agent.gen.get_state(), torch.Generator().manual_seed(seeds.replay).get_state())
    assert agent.rng.random() == np.random.default_rng(seeds.exploration).random()
    assert np.array_equal(SnapshotSelector(cfg, twin=None, steps=0).seeds, seeds.selection)
