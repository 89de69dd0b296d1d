"""The physical space as the trainer sees it: where a policy is judged, every UAV real and
noiseless (the true world where the scenario has one, else the model, which is then the
truth). It gives the agent worlds to fly its own policy in and the bound to compare with,
never the world's rates: the agent does not import the truth (``mavtwin.oracle``)."""

from __future__ import annotations

from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.model.scenario import Scenario
from mavtwin.oracle import truth


class PhysicalSpace:
    def __init__(self, sc: Scenario) -> None:
        self.sc = sc

    def worlds(self, episodes: int) -> BatchedMixedFleet:
        """``episodes`` batched worlds with every UAV physical (the in-process stand-in)."""
        return BatchedMixedFleet(self.sc, episodes, physical=self.sc.uavs.count, delta=0.0)

    def bound_return(self) -> float:
        """episode.slots x the static bound of this space."""
        return truth.bound_return(self.sc)
