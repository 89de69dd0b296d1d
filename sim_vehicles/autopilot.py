"""Flight logic: modes, arming, takeoff/land/RTL and set-point following. No I/O.

Times are integer microseconds of vehicle time. Every decision returns a MAV_RESULT and,
where a real autopilot would say why, a STATUSTEXT line. The px4 flavour follows PX4 where the
two differ: set-points kept before OFFBOARD and needed to enter it, offboard loss as a
failsafe, the takeoff ramp, landing detection and the disarm timers (``COM_*``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import fence, response
from . import kinematics as kin
from .modes import GUIDED, LAND, RTL, TAKEOFF, Flavour, Mode
from .params import ParamTable
from .position_laws import XY_LAW_ACCEL, law_xy, law_xy_for, law_z
from .wire.dialect import mavlink as m

ACCEPTED, DENIED, FAILED = m.MAV_RESULT_ACCEPTED, m.MAV_RESULT_DENIED, m.MAV_RESULT_FAILED
TEMPORARILY_REJECTED = m.MAV_RESULT_TEMPORARILY_REJECTED
FORCE_MAGIC = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2 that skips checks
SUBSTEP_US = 100_000
AIRBORNE_M = 0.2


@dataclass(frozen=True, slots=True)
class Setpoint:
    velocity: tuple[float, float, float] | None
    position: tuple[float, float, float] | None
    t_us: int


class Autopilot:
    def __init__(self, flavour: Flavour, params: ParamTable) -> None:
        self.flavour = flavour
        self.params = params
        self.px4 = flavour.name == "px4"
        self._to_target = law_xy_for(self.px4)
        """The horizontal law toward a GUIDED position target (holds, takeoff, LAND and RTL stop on theirs: ``law_xy``)."""
        self._takeoff_us = 0
        self._unstable_said = False
        self._flew = False
        """Airborne since arming: PX4 times a disarm on the ground by COM_DISARM_LAND, else PRFLT."""
        self._touchdown_us: int | None = None
        self.mode: Mode = flavour.by_name(flavour.boot)
        self._response_cache: tuple = (-1, None)
        self.armed = False
        self.landed = True
        self.takeoff_alt: float | None = None
        self.hold: tuple[float, float, float] | None = None
        self.setpoint: Setpoint | None = None
        self._ground_since_us = 0
        self.gcs_heard_us: int | None = None
        """Last GCS heartbeat; the GCS failsafe watches it once one has been heard."""
        self.failsafe_since_us: int | None = None
        """When the GCS failsafe started hovering; None when it is not active."""
        self.fence_breach: str | None = None
        """The fence breached ("circle", "altitude"), acted on once; None while inside."""

    def heard_gcs(self, now_us: int) -> None:
        self.gcs_heard_us = now_us
        self.failsafe_since_us = None  # a hover not yet turned into RTL ends; RTL goes on

    def _gcs_silent(self, now_us: int) -> bool:
        p = self.params
        return (p["FS_GCS_ENABLE"] >= 1 and self.gcs_heard_us is not None and self.armed and not self.landed
                and now_us - self.gcs_heard_us >= p["FS_GCS_TIMEOUT"] * 1e6)

    # -- readiness -------------------------------------------------------------------
    def ready(self, now_us: int) -> bool:
        """Pre-arm checks pass: the EKF uses GPS (ArduCopter refuses to arm before)."""
        return now_us >= self.params["SIM_PREARM_S"] * 1e6

    def position_ready(self, now_us: int) -> bool:
        """The EKF has an origin: home and the global position exist. ArduCopter 4.5.2 SITL
        gets here 18 s after boot, 22 s before it will arm."""
        return now_us >= self.params["SIM_EKF_ORIGIN_S"] * 1e6

    def local_ready(self, now_us: int) -> bool:
        """LOCAL_POSITION_NED exists. ArduCopter SITL sends none until its EKF uses GPS (with the
        pre-arm checks); PX4's SIH estimator has a local position 1.9 s after boot."""
        return now_us >= self.params["SIM_LOCAL_POS_S"] * 1e6

    # -- commands ----------------------------------------------------------------------
    def arm(self, now_us: int, force: bool) -> tuple[int, str | None]:
        if self.armed:
            return ACCEPTED, None
        force = force or self.params["ARMING_CHECK"] == 0
        if not force and not self.ready(now_us):  # (each autopilot's answer and words, as SITL gives them)
            if self.px4:
                return TEMPORARILY_REJECTED, "Arming denied: Resolve system health failures first\t"  # (PX4 ends its texts with a tab)
            return FAILED, "Arm: Need Position Estimate"
        if not force and now_us < (self.params["SIM_PREARM_S"] + self.params["SIM_ARM_UNSTABLE_S"]) * 1e6:
            first, self._unstable_said = not self._unstable_said, True  # PX4 names the failed check once
            return TEMPORARILY_REJECTED, ("Preflight Fail: horizontal velocity unstable\n" if first else "") + \
                "Arming denied: Resolve system health failures first\t"
        if not force and not self.mode.armable:
            return FAILED, f"Arm: Mode {self.mode.name} not armable"
        self.armed = True
        self._ground_since_us = now_us
        self._flew = False
        return ACCEPTED, "Armed by external command\t" if self.px4 else "Arming motors"

    def disarm(self, force: bool) -> tuple[int, str | None]:
        if not self.armed:
            return ACCEPTED, None
        if not self.landed and not force:
            return FAILED, "Disarm: vehicle in air (force to override)"
        self._disarm()
        return ACCEPTED, "Disarming motors"

    def _disarm(self) -> None:
        self.armed = False
        self.takeoff_alt = None
        self.setpoint = None
        if self.px4 and self.mode.behaviour in (LAND, RTL, TAKEOFF):
            self.mode = self.flavour.by_name(self.flavour.hold)  # PX4 leaves AUTO.LAND once disarmed

    def _sp_timeout_s(self) -> float:
        """A velocity set-point lapses after this (PX4: offboard is lost, a failsafe follows)."""
        return self.params["COM_OF_LOSS_T"] if self.px4 else self.params["GUID_TIMEOUT"]

    def _offboard_fresh(self, now_us: int) -> bool:
        sp = self.setpoint
        return sp is not None and now_us - sp.t_us < self.params["COM_OF_LOSS_T"] * 1e6

    def set_mode(self, custom_mode: int, s: kin.State, now_us: int) -> tuple[int, str | None]:
        mode = self.flavour.by_custom(custom_mode)
        if mode is None:
            return DENIED, f"Mode change to {custom_mode} refused: unknown mode"
        if self.px4 and mode.behaviour == GUIDED and mode is not self.mode and not self._offboard_fresh(now_us):
            # PX4 enters OFFBOARD only while set-points stream
            return TEMPORARILY_REJECTED, "Switching to Offboard is currently not available"
        self._enter(mode, s)
        return ACCEPTED, None

    def _enter(self, mode: Mode, s: kin.State) -> None:
        if mode is not self.mode:
            if not (self.px4 and mode.behaviour == GUIDED):  # PX4 flies the set-point it was streamed
                self.setpoint = None
            if mode.behaviour != TAKEOFF:
                self.takeoff_alt = None
        self.mode = mode
        self.hold = (s.x, s.y, s.z)

    def takeoff(self, alt_m: float, s: kin.State, now_us: int) -> tuple[int, str | None]:
        if not math.isfinite(alt_m) or not 0.5 <= alt_m <= 1000.0:
            return DENIED, "Takeoff: altitude must be in [0.5, 1000] m"
        if not self.armed:
            return FAILED, "Takeoff: not armed"
        if not self.landed:
            return FAILED, "Takeoff: already flying"
        takeoff_mode = self.flavour.takeoff
        if takeoff_mode is None and self.mode.behaviour != GUIDED:
            return FAILED, f"Takeoff: not in {self.flavour.guided}"
        if takeoff_mode is not None:
            self._enter(self.flavour.by_name(takeoff_mode), s)
        self.takeoff_alt = alt_m
        self._takeoff_us = now_us
        self.hold = (s.x, s.y, -alt_m)
        return ACCEPTED, None

    def land(self, s: kin.State) -> tuple[int, str | None]:
        self._enter(self.flavour.by_name(self.flavour.land), s)
        return ACCEPTED, None

    def rtl(self, s: kin.State) -> tuple[int, str | None]:
        self._enter(self.flavour.by_name(self.flavour.rtl), s)
        return ACCEPTED, None

    def set_target(self, sp: Setpoint) -> int:
        """Velocity/position set-point; obeyed only in the guided (offboard) mode. PX4 keeps one
        silently in any mode: it is the stream that lets OFFBOARD be entered."""
        if self.mode.behaviour != GUIDED and not self.px4:
            return TEMPORARILY_REJECTED
        self.setpoint = sp
        return ACCEPTED

    # -- control law -------------------------------------------------------------------
    def _stopping_point(self, s: kin.State) -> tuple[float, float, float]:
        """Where braking from the current velocity ends: the lag's travel, then the stopping law's."""
        r = self._response()
        speed = math.hypot(s.vx, s.vy)
        if speed == 0.0:
            return (s.x, s.y, s.z)
        d = speed * r.lag_s + speed * speed / (2.0 * XY_LAW_ACCEL * r.accel_xy)
        return (s.x + s.vx / speed * d, s.y + s.vy / speed * d, s.z)

    def _spooling(self, now_us: int) -> bool:
        return self.landed and now_us - self._takeoff_us < self.params["SIM_TKOFF_DELAY_S"] * 1e6

    def spool_window_us(self) -> tuple[float, float] | None:
        """While a takeoff waits on the ground: when the motors start spooling up to hover
        thrust, and when it climbs (ArduCopter 4.5.2 SITL draws 0 A for 2.6 s after the ACK,
        then ramps to hover current in 0.7 s, MOT_SPOOL_TIME, and lifts off)."""
        if not (self.landed and self.takeoff_alt is not None):
            return None
        end = self._takeoff_us + self.params["SIM_TKOFF_DELAY_S"] * 1e6
        spool = self.params["COM_SPOOLUP_TIME" if self.px4 else "MOT_SPOOL_TIME"] * 1e6
        return max(float(self._takeoff_us), end - spool), end

    def _response(self) -> response.Response:
        if self._response_cache[0] != self.params.version:
            self._response_cache = (self.params.version, response.for_flavour(self.params, self.px4))
        return self._response_cache[1]

    def target(self, now_us: int, s: kin.State) -> tuple[tuple[float, float, float], bool]:
        """Commanded velocity (NED) now, and whether it depends on position (needs substeps)."""
        p = self.params
        if not self.armed or (self.landed and self.takeoff_alt is None):
            return (0.0, 0.0, 0.0), False
        r = self._response()
        up, dn = p["WPNAV_SPEED_UP"] / 100.0, p["WPNAV_SPEED_DN"] / 100.0
        vmax = p["WPNAV_SPEED"] / 100.0
        if self.takeoff_alt is not None:
            hx, hy, _ = self.hold or (s.x, s.y, 0.0)
            if self._spooling(now_us):  # ArduCopter spools up and slews its throttle first
                return (0.0, 0.0, 0.0), False
            if self.px4:  # MPC_TKO_SPEED, reached over MPC_TKO_RAMP_T from the climb's start (PX4 SITL: liftoff, then the ramp)
                ramp, climbing_us = p["MPC_TKO_RAMP_T"] * 1e6, now_us - self._takeoff_us - p["SIM_TKOFF_DELAY_S"] * 1e6
                up = p["MPC_TKO_SPEED"] * (min(1.0, max(climbing_us, 0.0) / ramp) if ramp > 0 else 1.0)
            err = -self.takeoff_alt - s.z
            vz = -max(0.3 if err < -0.5 else 0.0, min(up, -law_z(err, r.accel_z, -up, dn)))
            return (*law_xy(hx - s.x, hy - s.y, s, r, vmax), vz), True
        behaviour = self.mode.behaviour
        if behaviour == GUIDED and self.setpoint is not None:
            sp = self.setpoint
            if sp.position is not None:
                tx, ty, tz = sp.position
                return (*self._to_target(tx - s.x, ty - s.y, s, r, vmax), law_z(tz - s.z, r.accel_z, -up, dn)), True
            if now_us - sp.t_us < self._sp_timeout_s() * 1e6:
                return sp.velocity, False
        if behaviour == LAND:
            hx, hy, _ = self.hold or (s.x, s.y, 0.0)
            if self.px4:
                rate = p["MPC_LAND_SPEED"] if -s.z < 5.0 else dn
            else:
                rate = p["LAND_SPEED"] / 100.0 if -s.z < 10.0 else dn
            return (*law_xy(hx - s.x, hy - s.y, s, r, vmax), rate), True
        if behaviour == RTL:
            return self._rtl_target(s, r, vmax, up, dn), True
        hx, hy, hz = self.hold or (s.x, s.y, s.z)
        return (*law_xy(hx - s.x, hy - s.y, s, r, vmax), law_z(hz - s.z, r.accel_z, -up, dn)), True

    def _rtl_target(self, s: kin.State, r: response.Response, vmax: float, up: float, dn: float) -> tuple[float, float, float]:
        rtl_alt = max(self.params["RTL_ALT"] / 100.0, 0.0)
        dist = math.hypot(s.x, s.y)
        if dist <= 1.0:
            return (*law_xy(-s.x, -s.y, s, r, vmax), self.params["LAND_SPEED"] / 100.0)
        if -s.z < rtl_alt - 0.5:
            return (0.0, 0.0, -up)
        return (*law_xy(-s.x, -s.y, s, r, vmax), law_z(-rtl_alt - s.z, r.accel_z, -up, dn))

    # -- transitions ---------------------------------------------------------------------
    def update(self, now_us: int, s: kin.State) -> list[str]:
        """Apply what time and motion decide: takeoff done, touchdown, timeouts."""
        said: list[str] = []
        alt = -s.z
        if self.landed and alt > AIRBORNE_M:
            self.landed = False
            self._flew = True
        if self.takeoff_alt is not None and alt >= self.takeoff_alt - 0.1:
            self.hold = (s.x, s.y, -self.takeoff_alt)
            self.takeoff_alt = None
            if self.mode.behaviour == TAKEOFF:
                self.mode = self.flavour.by_name(self.flavour.hold)
        if self.failsafe_since_us is None and self._gcs_silent(now_us) and self.mode.behaviour != RTL and self.mode.behaviour != LAND:
            self.failsafe_since_us = now_us  # like ArduCopter's FS_GCS: stop, hold, then come home
            self._enter(self.flavour.by_name(self.flavour.hold), s)
            said.append("GCS Failsafe: hovering")
        if self.failsafe_since_us is not None and now_us - self.failsafe_since_us >= self.params["SIM_FS_HOVER_S"] * 1e6:
            self.failsafe_since_us = None
            self.gcs_heard_us = None  # RTL now owns the flight; it lands and disarms
            self._enter(self.flavour.by_name(self.flavour.rtl), s)
            said.append("GCS Failsafe: RTL")
        said += self._check_fence(s)
        if self.px4 and self.armed and self.mode.behaviour == GUIDED and not self._offboard_fresh(now_us):
            said.append(self._offboard_lost(s))
        sp = self.setpoint
        if (
            not self.px4
            and sp is not None
            and sp.velocity is not None
            and now_us - sp.t_us >= self.params["GUID_TIMEOUT"] * 1e6
        ):
            self.setpoint = None
            self.hold = self._stopping_point(s)  # ArduCopter brakes to a stop and holds there
        if not self.landed and alt <= 0.02 and s.vz >= 0.0 and self.takeoff_alt is None and self._detected_landing(now_us):
            self.landed = True
            self._ground_since_us = now_us
            if self.armed and self.mode.behaviour in (LAND, RTL) and not self.px4:
                self._disarm()
                said.append("Disarming motors")
        delay = self._ground_delay_s()
        if (
            self.armed
            and self.landed
            and self.takeoff_alt is None
            and delay > 0
            and now_us - self._ground_since_us >= delay * 1e6
        ):
            self._disarm()
            said.append("Disarming motors")
        return said

    def _detected_landing(self, now_us: int) -> bool:
        """ArduCopter: on touchdown. PX4's land detector takes SIM_LAND_DET_S more, armed."""
        if not self.px4 or not self.armed:
            return True
        if self._touchdown_us is None:
            self._touchdown_us = now_us
        if now_us - self._touchdown_us >= self.params["SIM_LAND_DET_S"] * 1e6:
            self._touchdown_us = None
            return True
        return False

    def _ground_delay_s(self) -> float:
        """Armed on the ground with no takeoff: disarm after this (0 or less: never)."""
        if not self.px4:
            return self.params["DISARM_DELAY"]
        return self.params["COM_DISARM_LAND"] if self._flew else self.params["COM_DISARM_PRFLT"]

    def _offboard_lost(self, s: kin.State) -> str:
        """PX4's offboard-loss failsafe (COM_OBL_RC_ACT; with no RC the manual modes fall to Hold)."""
        act = int(self.params["COM_OBL_RC_ACT"])
        name = {3: self.flavour.rtl, 4: self.flavour.land}.get(act, self.flavour.hold)
        self._enter(self.flavour.by_name(name), s)
        return f"Failsafe: offboard control lost, {self.mode.name}"

    def next_event_us(self, now_us: int) -> float:
        """The next instant a timer of ``update`` fires, strictly after ``now_us``."""
        times = [self.params["SIM_PREARM_S"] * 1e6, self.params["SIM_EKF_ORIGIN_S"] * 1e6, self.params["SIM_LOCAL_POS_S"] * 1e6]
        sp = self.setpoint
        if sp is not None and (sp.velocity is not None or self.px4):
            times.append(sp.t_us + self._sp_timeout_s() * 1e6)
        if self.armed and self.landed and self.takeoff_alt is None and self._ground_delay_s() > 0:
            times.append(self._ground_since_us + self._ground_delay_s() * 1e6)
        if self._touchdown_us is not None:
            times.append(self._touchdown_us + self.params["SIM_LAND_DET_S"] * 1e6)
        window = self.spool_window_us()
        if window is not None:
            times.extend(window)
        if self.params["FS_GCS_ENABLE"] >= 1 and self.gcs_heard_us is not None and self.failsafe_since_us is None:
            times.append(self.gcs_heard_us + self.params["FS_GCS_TIMEOUT"] * 1e6)
        if self.failsafe_since_us is not None:
            times.append(self.failsafe_since_us + self.params["SIM_FS_HOVER_S"] * 1e6)
        return min((math.ceil(t) for t in times if t > now_us), default=math.inf)

    def _check_fence(self, s: kin.State) -> list[str]:
        """A breach of the autopilot's own fence: said, and acted on once (``fence.py``)."""
        kind = fence.breached(self.params, self.px4, s) if self.armed and not self.landed else None
        if kind is None or self.fence_breach is not None:
            self.fence_breach = kind
            return []
        self.fence_breach = kind
        self.failsafe(fence.action(self.params, self.px4), s)
        return [fence.text(kind, self.px4)]

    def failsafe(self, act: str | None, s: kin.State) -> None:
        """A failsafe's behaviour ("rtl", "land", "hold"), while flying; a landing is never undone,
        and a return only gives way to a landing."""
        if act is None or not self.armed or self.landed or self.mode.behaviour == LAND or (act != "land" and self.mode.behaviour == RTL):
            return
        self._enter(self.flavour.by_name({"rtl": self.flavour.rtl, "land": self.flavour.land, "hold": self.flavour.hold}[act]), s)

    def landed_state(self) -> int:
        if self.takeoff_alt is not None:
            return m.MAV_LANDED_STATE_TAKEOFF
        if self.landed:
            return m.MAV_LANDED_STATE_ON_GROUND
        if self.mode.behaviour == LAND:
            return m.MAV_LANDED_STATE_LANDING
        return m.MAV_LANDED_STATE_IN_AIR
