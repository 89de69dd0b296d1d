"""The physical space as the trainer sees it: where a policy is judged, every UAV real and
noiseless (the true world where the scenario has one, else the model, which is then the
truth). It gives the agent worlds to fly its own policy in and the bound to compare with,
never the world's rates: the agent does not import the truth (``mavtwin.oracle``)."""

from __future__ import annotations

import numpy as np

from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.model import mobility
from mavtwin.model.scenario import Scenario
from mavtwin.oracle import truth


class PhysicalSpace:
    def __init__(self, sc: Scenario) -> None:
        self.sc = sc

    def worlds(self, episodes: int) -> BatchedMixedFleet:
        """``episodes`` batched worlds with every UAV physical (the in-process stand-in)."""
        return BatchedMixedFleet(self.sc, episodes, physical=self.sc.uavs.count, delta=0.0, first_episode=mobility.JUDGED_EPISODE)

    def bound_return(self) -> float | None:
        """episode.slots x the static bound of this space; None where the objective is not the
        unweighted sum rate of users who stand still, which alone that placement bounds
        (``placement_return`` then)."""
        return truth.bound_return(self.sc) if self.sc.has_static_bound else None

    def placement_return(self) -> float:
        """The objective's return of the sum rate's static placement held for an episode: a
        reference for any objective (the bound itself under the paper's reward), not a bound."""
        xy = truth.bound_placement(self.sc).xy[None]
        w = self.worlds(1)
        w.reset(0)
        total = 0.0
        for _ in range(self.sc.episode.slots):
            w.intend(np.zeros((1, self.sc.uavs.count), dtype=int))
            total += float(w.commit(xy.copy()).objective[0])  # (the core takes the array as its own)
        return total
