"""Setting a vehicle's own fence at bring-up, sans-IO: PARAM_SET for each of the fence's
parameters (``autopilots.fence_params``), each read back from the PARAM_VALUE the autopilot
answers with, retried while unanswered (10 rounds: at 20 % loss each way a parameter is
unanswered 10 times running about once in 28,000). A value read back other than the one set is a
refusal; a parameter never answered after ``tries`` rounds is one the autopilot lacks (a
build without a fence). Either ends the bring-up with one line that says which."""

from __future__ import annotations

import math

from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.param_encoding import decode, encode


class FenceSetup:
    def __init__(self, params: tuple[tuple[str, float, int], ...], bytewise: bool = False, tries: int = 10) -> None:
        """``params``: (name, value, MAV_PARAM_TYPE); ``bytewise``: the autopilot's encoding (PX4)."""
        self.want = {n: v for n, v, _ in params}
        self.kinds = {n: k for n, _, k in params}
        self.bytewise = bytewise
        self.pending = dict(self.want)
        self.tries, self.rounds = tries, 0
        self.error = ""
        """Why the fence could not be set ('' while it may yet be)."""

    @property
    def done(self) -> bool:
        return not self.pending and not self.error

    def messages(self, sysid: int, compid: int) -> list:
        """The next round of PARAM_SETs (none once done or failed)."""
        if self.done or self.error:
            return []
        if self.rounds >= self.tries:
            names = ", ".join(self.pending)
            self.error = (f"fence: no answer to PARAM_SET {names} after {self.tries} tries: the autopilot has no such "
                          "parameter (a build without a fence?), so the twin will not fly it")
            return []
        self.rounds += 1
        return [m.MAVLink_param_set_message(sysid, compid, name.encode(), encode(v, self.kinds[name], self.bytewise), self.kinds[name])
                for name, v in self.pending.items()]

    def answer(self, name: str, raw: float, kind: int) -> None:
        """A PARAM_VALUE for ``name``: the value the autopilot keeps, as it encodes it."""
        if name not in self.pending:
            return
        value, want = decode(raw, kind, self.bytewise), self.want[name]
        if math.isclose(value, want, rel_tol=1e-6, abs_tol=1e-3):
            del self.pending[name]
        else:
            self.error = f"fence: the autopilot kept {name} at {value:g} where {want:g} was set (refused), so the twin will not fly it"

    def read_back(self) -> dict[str, float]:
        """What was set and read back (empty until done)."""
        return dict(self.want) if self.done else {}
