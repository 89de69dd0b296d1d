"""The one table of every model-based baseline, by name: the heuristic and the planners. Its
own module, so that ``baselines`` (the leaf primitives every planner builds on) imports no
planner."""

from __future__ import annotations

import functools

from mavtwin.model.baselines import episode_return, heuristic_return
from mavtwin.model.disk_cache import disk_cached
from mavtwin.model.planners import Beam, Greedy
from mavtwin.model.scenario import Scenario
from mavtwin.model.trajectory_plan import Trajectory


@functools.lru_cache(maxsize=64)
@disk_cached
def named_baselines(sc: Scenario, horizon: int = 3, beam: int = 16) -> dict[str, float]:
    """Every model-based baseline's noiseless episode return, by name: the heuristic, the
    one-step greedy planner, the receding-horizon beam planner and the whole-episode
    trajectory planner. The one table the bench, the report and ``mavtwin scenario`` print
    (cached: the beam costs seconds)."""
    beam_pol = Beam(sc, horizon, beam)
    return {"heuristic": heuristic_return(sc), "greedy": episode_return(sc, Greedy(sc)), beam_pol.name: episode_return(sc, beam_pol),
            Trajectory.name: episode_return(sc, Trajectory(sc))}
