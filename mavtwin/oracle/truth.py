"""The world behind the wire, for the in-process worlds: they stand in for the physical
vehicles, so, as the simulator does, they measure the true world of the scenario's file
(``sim_vehicles.world``); and the oracle that judges in it (the world's bound and baselines,
random headings' floor). The twin's model side and the agent never load it."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from mavtwin.errors import ConfigError
from mavtwin.model.disk_cache import disk_cached
from mavtwin.model.scenario import Scenario, packaged_dir

# The oracle's functions below import the baselines (and so torch) where they are called: the
# batched core needs only ``truth_of``, and the Gymnasium env loads no torch.


@functools.lru_cache(maxsize=16)
def _world(source: Path):
    from sim_vehicles.world import load_world  # loaded only where a world is measured in-process

    return load_world(source, packaged_dir())


def truth_of(sc: Scenario):
    """The true world of a scenario whose physical UAVs report their rates: ``.rates(xy)``
    gives (..., N, M) for UAVs at (..., M, 2)."""
    if sc.source is None:
        raise ConfigError(f"scenario {sc.name}: physical_rates = 'reported' needs the world of the scenario's file, "
                          "and this one was built in code: load it from a file")
    return _world(sc.source)


@functools.lru_cache(maxsize=16)
@disk_cached
def world_placement(sc: Scenario):
    """The static bound in the true world: the best placement among the world's grid points
    (its loss maps' own grid), by coordinate ascent from the model's best placement and from
    random starts. The world's, so that shares of the bound compare across scenarios; an
    oracle's, since only an oracle knows the truth. A ``baselines.Placement``."""
    from mavtwin.model.baselines import best_placement, table_placement

    world = truth_of(sc)
    cand = world.grid.points().reshape(-1, 2)
    table = world.rates(cand).T  # (C, N): each candidate as one UAV
    m = sc.uavs.count
    near = np.linalg.norm(cand[:, None] - best_placement(sc).xy[None], axis=-1).argmin(0)
    rng = np.random.default_rng(0)
    starts = np.vstack([near[None], rng.integers(0, len(cand), (7, m))])
    return table_placement(table, cand, m, starts)


@functools.lru_cache(maxsize=16)
@disk_cached
def world_baselines(sc: Scenario, horizon: int = 3, beam: int = 16) -> dict:
    """Every model-based baseline twice: as planned (its return on the twin's model, where it
    planned) and as measured (the same headings judged in the true world); the trajectory
    planner once more on the truth itself (an oracle), and the world's static bound and
    episode upper bound. The
    value of knowing the truth is the oracle's trajectory over the model's, both measured."""
    from mavtwin.model.baseline_table import named_baselines
    from mavtwin.model.baselines import FlyToPlacement, episode_return
    from mavtwin.model.episode_bound import episode_bound_on
    from mavtwin.model.planners import Beam, Greedy
    from mavtwin.model.trajectory_plan import Trajectory, lattice, plan_on

    world = truth_of(sc)
    planned = named_baselines(sc, horizon, beam)
    policies = {"heuristic": FlyToPlacement(sc), "greedy": Greedy(sc), (b := Beam(sc, horizon, beam)).name: b,
                Trajectory.name: Trajectory(sc)}
    measured = {name: episode_return(sc, pol, world.rates) for name, pol in policies.items()}
    oracle = Trajectory(sc, plan_on(sc, world.rates(lattice(sc)[0]).T))
    on_truth = episode_return(sc, oracle, world.rates)
    model_traj = measured[Trajectory.name]
    return {"planned": planned, "measured": measured, "trajectory_on_truth": on_truth,
            "bound_return": world_placement(sc).sum_rate * sc.episode.slots,
            "episode_upper_bound": episode_bound_on(sc, world.rates).upper,
            "value_of_truth": on_truth / model_traj - 1.0}


def bound_placement(sc: Scenario):
    """The static placement that bounds the sum rate in the space the policy is judged in: the
    true world's where physical UAVs report rates, else the twin's model's (then the truth)."""
    from mavtwin.model.baselines import best_placement

    return world_placement(sc) if sc.twin.physical_rates == "reported" else best_placement(sc)


def bound_return(sc: Scenario) -> float:
    """episode.slots x the static bound of the space the policy is judged in."""
    return bound_placement(sc).sum_rate * sc.episode.slots


def random_headings(sc: Scenario, episodes: int = 200, seed: int = 0) -> np.ndarray:
    """Per-slot sum rate of uniformly random headings flown in the physical space (the true
    world where there is one, else the model, which is then the truth), one value per
    episode: the floor a policy that learned nothing would stay at."""
    from mavtwin.model.baselines import random_returns

    judge = truth_of(sc).rates if sc.twin.physical_rates == "reported" else None
    return random_returns(sc, episodes, seed, judge) / sc.episode.slots
