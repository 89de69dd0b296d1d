"""One basis for learning curves: a run's curve is the greedy policy's R in the physical
space (the truth where the scenario has a world), never the training basis; snapshot
selection scores on the twin's own model and never reads the truth."""

import numpy as np

from mavtwin.agent.dqn import DQNConfig, RunConfig, train
from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.model.calibration import TwinChannel
from mavtwin.model.scenario import load
from mavtwin.oracle.truth import random_headings, truth_of


def test_the_curve_is_the_physical_space_and_the_training_basis_is_kept_apart(tmp_path):
    # paper-urban's twin model knows no buildings: the two bases differ
    cfg = DQNConfig(scenario="paper-urban", physical=0, steps=12_800, n_envs=64, mavlink_worlds=0, select_every=0, curve_every=3200,
                    learning_starts=1000)
    r = train(cfg, RunConfig(threads=1), run_dir=tmp_path / "run")
    steps = [p["step"] for p in r.curve]
    assert steps[0] == 0 and steps[-1] == r.steps and [s // 3200 for s in steps] == list(range(len(steps)))
    # the last point is the network the run ends with, judged where the result is: the same number
    assert r.curve[-1]["physical_R"] == r.physical_return / r.slots
    train_basis = np.array([h["train_basis_return"] / r.slots for h in r.history])
    assert abs(train_basis[-1] - r.curve[-1]["physical_R"]) > 20  # the twin's model is not the truth here
    rows = (tmp_path / "run" / "curve.csv").read_text().splitlines()
    assert rows[0] == "step,physical_R" and [int(x.split(",")[0]) for x in rows[1:]] == steps


def test_selection_scores_on_the_twins_model_and_never_reads_the_truth():
    sc = load("paper-urban")
    heads = np.array([[1, 0, 1, 0], [0, 1, 1, 1]])
    twin = BatchedMixedFleet(sc, 2, physical=2, delta=0.0, model_only=True)
    world = BatchedMixedFleet(sc, 2, physical=2, delta=0.0)
    twin.reset([0, 1]), world.reset([0, 1])
    for _ in range(5):
        a, b = twin.step(heads), world.step(heads)
    ch = TwinChannel(sc.channel)
    model = ch.rates(twin.xy, sc.user_xy(), sc.uavs.height_m)  # (E, N, M): every UAV on the twin's model
    assert np.allclose(a.sum_rate, model.max(-1).sum(-1))
    # the trainer's own worlds fly the physical two in the truth: another number from the same flight
    mixed = np.concatenate([truth_of(sc).rates(world.xy[:, :2]), ch.rates(world.xy, sc.user_xy(), sc.uavs.height_m)[..., 2:]], -1)
    assert np.allclose(b.sum_rate, mixed.max(-1).sum(-1)) and np.allclose(twin.xy, world.xy)
    assert np.abs(a.sum_rate - b.sum_rate).min() > 1.0


def test_random_headings_are_flown_in_the_physical_space():
    sc = load("paper-urban")
    r = random_headings(sc, episodes=40)
    assert r.shape == (40,) and np.isfinite(r).all()
    # in the truth, among the buildings, random flight earns far less than on the twin's open model
    model = load("paper")
    assert r.mean() < random_headings(model, episodes=40).mean() - 200
