"""The fleet supervisor: what training does when a physical vehicle is lost.

It waits for the vehicles, up to ``rejoin_s`` (a launched fleet that died is relaunched on
the same ports), and flies them home again. If they come back the caller drops the
interrupted episode and goes on; if not, it stops with a checkpoint (``TrainingStopped``).
A vehicle that a pilot took is never switched back: it is waited for until it is in the
guided mode again or the operator hands it back (``handed_back``, from ``mavtwin hand-back``).
While it waits every world waits: the batched worlds step together, so the virtual UAVs and
the other worlds cannot train on without it.
"""

from __future__ import annotations

import time
from typing import Callable

from mavtwin.envs.worlds import MixedWorlds
from mavtwin.errors import UserError
from mavtwin.link.session import LinkError
from mavtwin.twin.pack_swaps import SwapNeverCame


class TrainingStopped(UserError, RuntimeError):
    """A physical vehicle was lost mid-run; the run directory holds a checkpoint to resume."""


class FleetSupervisor:
    def __init__(self, env: MixedWorlds, rejoin_s: float, say: Callable[[str], None],
                 handed_back: Callable[[], bool] | None = None) -> None:
        self.env, self.rejoin_s, self.say, self.handed_back = env, rejoin_s, say, handed_back
        self.rejoins = 0

    def recover(self, exc: LinkError, steps: int) -> bool:
        """True once every vehicle is back and home; False if they did not come in time."""
        if self.env.uavs is None or self.rejoin_s <= 0 or isinstance(exc, SwapNeverCame):
            return False  # (no new pack came in its own, longer wait: save and stop)
        self.say(f"step {steps}: {exc}; waiting up to {self.rejoin_s:.0f} s for the vehicles to come back")
        deadline = time.monotonic() + self.rejoin_s
        while True:  # on a lossy link the homing flight can lose them again: keep trying
            try:
                self.env.uavs.rejoin(max(1.0, deadline - time.monotonic()), self.handed_back,
                                     lambda line: self.say(f"step {steps}: {line}"))
                self.env.home()
                break
            except LinkError:
                if time.monotonic() >= deadline:
                    return False
        self.rejoins += 1
        self.say(f"step {steps}: the vehicles are back; the interrupted episode is dropped")
        return True

    @staticmethod
    def stopped(exc: LinkError, steps: int, where: str) -> TrainingStopped:
        if isinstance(exc, SwapNeverCame):
            return TrainingStopped(f"training stopped at step {steps}: {exc}; {where}")
        return TrainingStopped(f"training stopped at step {steps}: a physical vehicle was lost ({exc}); {where}")
