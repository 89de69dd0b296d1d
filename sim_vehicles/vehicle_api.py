"""What the vehicle's handlers see of it: narrow protocols, so that the message handlers
(``services``, ``commands``, ``setpoints``) and the telemetry builders (``telemetry``,
``telemetry_px4``, ``rate_payload``) depend on the attributes and verbs they use, not on
``Vehicle``, and the vehicle core has no import circle. ``Vehicle`` satisfies both."""

from __future__ import annotations

from collections import Counter
from typing import Protocol

from . import battery as bat
from . import kinematics as kin
from .autopilot import Autopilot
from .geo import Home
from .params import ParamTable
from .rc_switch import ModeSwitch
from .wire.dialect import mavlink as m


class VehicleState(Protocol):
    """Read by the telemetry builders: the vehicle as it is now."""

    sysid: int
    now_us: int
    epoch_unix_us: int
    home: Home
    params: ParamTable
    autopilot: Autopilot
    state: kin.State
    battery: bat.BatteryState
    power_w: float
    yaw: float

    def battery_params(self) -> bat.BatteryParams: ...

    def gps_noise(self, sigma: float) -> tuple[float, float]: ...

    def velocity_noise(self) -> tuple[float, float, float]: ...

    def heading_noise(self) -> float: ...


class StreamControl(Protocol):
    """The streams of the link being handled."""

    defaults_us: dict[int, int]

    def set(self, msg_id: int, interval_us: int | None, now_us: int) -> None: ...


class VehicleHandle(VehicleState, Protocol):
    """What a message handler may do: read the state, set streams, answer."""

    ignored: Counter
    mode_switch: ModeSwitch
    """The pilot's flight-mode switch, which RC_CHANNELS_OVERRIDE moves."""

    @property
    def streams(self) -> StreamControl: ...

    def send(self, msg: m.MAVLink_message, to_all: bool = False) -> None: ...

    def ack(self, msg, command: int, result: int, text: str | None = None) -> None: ...

    def statustext(self, text: str, severity: int) -> None: ...

    def emit_now(self, msg_id: int) -> int: ...

    def swap_pack(self, share: float = 1.0) -> None: ...
