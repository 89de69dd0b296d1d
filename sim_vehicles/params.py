"""The parameter table a vehicle serves over the MAVLink parameter protocol.

Names follow ArduCopter where the meaning matches; SIM_* are the simulator's own. The px4
flavour serves these and, on top, PX4's own names for what only it does (``PX4_SPECS``), with
PX4 SITL's boot timing (``FLAVOUR_DEFAULTS``). Values travel as float: cast in the ardupilot flavour, an
integer's bytes in the px4 flavour (``wire.param_encoding``), as each autopilot sends them; each has a valid range and a
PARAM_SET outside it is refused by echoing the unchanged value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .wire.dialect import mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32


@dataclass(frozen=True, slots=True)
class ParamSpec:
    name: str
    default: float
    lo: float
    hi: float
    kind: int = REAL32
    doc: str = ""
    read_only: bool = False


SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("SYSID_THISMAV", 1, 1, 255, INT32, "This vehicle's MAVLink system id", read_only=True),
    ParamSpec("SYSID_MYGCS", 255, 1, 255, INT32, "Ground station system id"),
    ParamSpec("ARMING_CHECK", 1, 0, 1, INT32, "Pre-arm checks: 1 = on, 0 = skipped"),
    ParamSpec("WPNAV_SPEED", 1000, 20, 2000, REAL32, "Speed toward position targets and home, cm/s"),
    ParamSpec("WPNAV_SPEED_UP", 250, 10, 1000, REAL32, "Climb rate for takeoff and RTL, cm/s"),
    ParamSpec("WPNAV_SPEED_DN", 150, 10, 500, REAL32, "Descent rate toward position targets, cm/s"),
    ParamSpec("LAND_SPEED", 50, 30, 200, REAL32, "Final descent rate, cm/s"),
    ParamSpec("RTL_ALT", 1500, 200, 8000, REAL32, "Return altitude, cm"),
    ParamSpec("DISARM_DELAY", 10, 0, 127, INT32, "Auto-disarm on the ground after, s (0 = never)"),
    ParamSpec("GUID_TIMEOUT", 3, 0.1, 5, REAL32, "Stop if no velocity set-point for, s"),
    ParamSpec("FS_GCS_ENABLE", 0, 0, 1, INT32, "GCS failsafe: 1 = on GCS silence, hover then RTL and land"),
    ParamSpec("FS_GCS_TIMEOUT", 5, 2, 120, REAL32, "GCS failsafe: silence before it triggers, s"),
    ParamSpec("SIM_FS_HOVER_S", 2, 0, 60, REAL32, "GCS failsafe: hover this long before RTL, s"),
    ParamSpec("BATT_CAPACITY", 3300, 100, 100000, INT32, "Battery capacity, mAh"),
    ParamSpec("SIM_SPEED_MAX", 15, 1, 40, REAL32, "Largest accepted horizontal speed set-point, m/s"),
    # the airframe (defaults: ArduCopter SITL's quad, fitted by `sim-vehicles fit` to a 4.5.2 SITL
    # flight at 10 Hz and the shipped fixture together: 6.0 W RMS; see battery.py and docs/parity.md)
    ParamSpec("SIM_HOVER_W", 355.2, 10, 5000, REAL32, "Hover power, W"),
    ParamSpec("SIM_DRAG_W", 0.198, 0, 100, REAL32, "Extra power per (m/s)^2 of horizontal speed, W"),
    ParamSpec("SIM_CLIMB_W", 10.39, 0, 1000, REAL32, "Extra power per m/s of climb, W"),
    ParamSpec("SIM_ACCEL_W", 37.15, 0, 1000, REAL32, "Extra power per m/s/s of upward acceleration, W"),
    ParamSpec("SIM_IDLE_W", 0, 0, 500, REAL32, "Power while disarmed, W"),
    ParamSpec("SIM_BATT_CELLS", 3, 1, 14, INT32, "Pack cells in series (4.2 V full, 3.5 V empty)"),
    ParamSpec("SIM_RPT_BITS", 4, 4, 8, INT32, "Bits per rate in a compact (TUNNEL) rate report: 4, or 8 (5 to 8 give 8)"),
    ParamSpec("SIM_BATT_SWAP_S", 30, 0, 3600, REAL32, "The ground crew swaps a flown pack this long after landing and disarm, s (0: never)"),
    ParamSpec("SIM_EKF_ORIGIN_S", 18, 0, 600, REAL32, "Time after boot until the EKF's origin and home exist, s"),
    ParamSpec("SIM_PREARM_S", 41.5, 0, 600, REAL32, "Time after boot until pre-arm checks pass (GPS in use), s"),
    ParamSpec("SIM_ARM_UNSTABLE_S", 0, 0, 60, REAL32,
              "After the pre-arm checks pass, arming is denied this long (PX4: horizontal velocity unstable), s"),
    ParamSpec("SIM_LOCAL_POS_S", 41.5, 0, 600, REAL32,
              "Time after boot until LOCAL_POSITION_NED (ArduCopter SITL: once its EKF uses GPS; PX4 SIH: 1.9 s), s"),
    ParamSpec("SIM_GPS_NOISE", 0.3, 0, 10, REAL32, "Std of raw GPS position noise, m"),
    # (ArduCopter 4.5.2 SITL lifts off 3.2-3.3 s after the ACK; 3.4 puts the model settled at 5 m
    # when it is, 8.1 s after the ACK, as its climb's top is 0.1 s quicker)
    ParamSpec("SIM_TKOFF_DELAY_S", 3.4, 0, 10, REAL32,
              "NAV_TAKEOFF's ACK to the climb: spool-up and throttle slew (ArduCopter 4.5.2 SITL: 3.2-3.3 s), s"),
    ParamSpec("SIM_VEL_NOISE", 0.01, 0, 1, REAL32, "Std of the estimate's velocity error, m/s (0: exact, and frames trimmed)"),
    ParamSpec("SIM_FENCE_RAD", 5000, 10, 100000, REAL32, "Largest accepted distance of a target from home, m"),
)


# How the position controller answers a set-point (``response.py``), by each autopilot's names
ARDUPILOT_DYNAMICS: tuple[ParamSpec, ...] = (
    ParamSpec("WPNAV_ACCEL", 250, 50, 500, REAL32, "Horizontal acceleration of guided velocity control, cm/s/s"),
    ParamSpec("WPNAV_ACCEL_Z", 100, 50, 500, REAL32, "Vertical acceleration, cm/s/s"),
    ParamSpec("PSC_JERK_XY", 5, 1, 20, REAL32, "Horizontal jerk, m/s/s/s"),
    ParamSpec("PSC_JERK_Z", 5, 5, 50, REAL32, "Vertical jerk, m/s/s/s"),
    ParamSpec("ATC_INPUT_TC", 0.15, 0, 1, REAL32, "Attitude input time constant: the airframe's lag behind the command, s"),
    ParamSpec("PSC_VELZ_P", 5, 1, 8, REAL32, "Vertical velocity loop gain, 1/s: the vertical lag is its inverse"),
    ParamSpec("MOT_SPOOL_TIME", 0.5, 0, 2, REAL32, "Takeoff: the motors spool up to hover thrust over the last this of SIM_TKOFF_DELAY_S, s"),
)
# a pilot's flight-mode switch (``rc_switch.py``): ArduCopter's names, defaults and ranges
ARDUPILOT_RC: tuple[ParamSpec, ...] = (
    ParamSpec("FLTMODE_CH", 5, 0, 16, INT32, "RC channel of the flight-mode switch (0: none)"),
    *(ParamSpec(f"FLTMODE{i}", 0, 0, 30, INT32, f"Flight mode at switch position {i} (custom mode number)") for i in range(1, 7)),
    ParamSpec("RC_OVERRIDE_TIME", 3, -1, 120, REAL32, "An RC override holds its channel this long after its last refresh, s"),
)
# the battery failsafe (``battery_failsafe.py``): ArduCopter's names, defaults and ranges
ARDUPILOT_BATTERY: tuple[ParamSpec, ...] = (
    ParamSpec("BATT_LOW_VOLT", 10.5, 0, 100, REAL32, "Low-battery voltage, V (0: off)"),
    ParamSpec("BATT_LOW_MAH", 0, 0, 100000, REAL32, "Low-battery remaining charge, mAh (0: off)"),
    ParamSpec("BATT_CRT_VOLT", 0, 0, 100, REAL32, "Critical-battery voltage, V (0: off)"),
    ParamSpec("BATT_CRT_MAH", 0, 0, 100000, REAL32, "Critical-battery remaining charge, mAh (0: off)"),
    ParamSpec("BATT_LOW_TIMER", 10, 0, 120, REAL32, "Voltage below a threshold this long before the failsafe, s"),
    ParamSpec("BATT_FS_LOW_ACT", 0, 0, 6, INT32, "Low battery: 0 none, 1 land, 2 RTL, 3 SmartRTL/RTL, 4 SmartRTL/land, 5 terminate, 6 RTL"),
    ParamSpec("BATT_FS_CRT_ACT", 0, 0, 6, INT32, "Critical battery: as BATT_FS_LOW_ACT"),
)
# the autopilot's own fence (``fence.py``): ArduCopter's names, defaults and ranges
ARDUPILOT_FENCE: tuple[ParamSpec, ...] = (
    ParamSpec("FENCE_ENABLE", 0, 0, 1, INT32, "Fence on"),
    ParamSpec("FENCE_TYPE", 7, 0, 15, INT32, "Fence kinds: 1 ceiling, 2 circle about home (4 polygon: not modelled)"),
    ParamSpec("FENCE_ACTION", 1, 0, 5, INT32, "On a breach: 0 report, 1 RTL, 2 land, 3 SmartRTL (RTL), 4 brake (land), 5 land"),
    ParamSpec("FENCE_ALT_MAX", 100, 10, 1000, REAL32, "Fence ceiling above home, m"),
    ParamSpec("FENCE_RADIUS", 150, 30, 10000, REAL32, "Fence circle's radius about home, m (ArduCopter 4.5.2 SITL: 150)"),
    ParamSpec("FENCE_MARGIN", 2, 1, 10, REAL32, "Distance inside the fence the autopilot keeps, m (reported, not modelled)"),
)
_RO = "as ArduCopter SITL reports it; not modelled"
# parameters ArduCopter saves, and so sends, unasked (``unasked.py``): values as SITL shows them
ARDUPILOT_REPORTED: tuple[ParamSpec, ...] = (
    *(ParamSpec(n, 0.0, -1e9, 1e9, REAL32, f"Gyro calibration, {_RO}", read_only=True) for n in (
        "INS_GYROFFS_X", "INS_GYROFFS_Y", "INS_GYROFFS_Z", "INS_GYR2OFFS_X", "INS_GYR2OFFS_Y", "INS_GYR2OFFS_Z",
        "INS_GYR3OFFS_X", "INS_GYR3OFFS_Y", "INS_GYR3OFFS_Z")),
    *(ParamSpec(n, 2752772, 0, 1e9, INT32, f"Gyro id, {_RO}", read_only=True) for n in ("INS_GYR_ID", "INS_GYR2_ID", "INS_GYR3_ID")),
    *(ParamSpec(n, 2753028, 0, 1e9, INT32, f"Accelerometer id, {_RO}", read_only=True) for n in ("INS_ACC_ID", "INS_ACC2_ID")),
    *(ParamSpec(n, 25.0, -100, 100, REAL32, f"Gyro calibration temperature, {_RO}", read_only=True)
      for n in ("INS_GYR1_CALTEMP", "INS_GYR2_CALTEMP")),
    ParamSpec("EK3_SRC1_POSXY", 3, 0, 6, INT32, f"EKF3 horizontal position source (3: GPS), {_RO}", read_only=True),
    ParamSpec("BARO1_GND_PRESS", 0.0, 0, 2e5, REAL32, "Ground pressure at the origin, Pa (set with the origin)", read_only=True),
    ParamSpec("BARO2_GND_PRESS", 0.0, 0, 2e5, REAL32, "Ground pressure at the origin, Pa (set with the origin)", read_only=True),
    ParamSpec("STAT_RUNTIME", 0, 0, 1e9, INT32, "Time since boot, s (saved every 30 s)", read_only=True),
    ParamSpec("STAT_FLTTIME", 0, 0, 1e9, INT32, "Time flown, s (saved every 30 s once it flew)", read_only=True),
)
PX4_DYNAMICS: tuple[ParamSpec, ...] = (
    ParamSpec("MPC_ACC_HOR", 3, 2, 15, REAL32, "Horizontal acceleration, m/s/s"),
    ParamSpec("MPC_ACC_UP_MAX", 4, 1, 15, REAL32, "Vertical acceleration, m/s/s"),
    ParamSpec("MPC_JERK_AUTO", 4, 1, 80, REAL32, "Jerk, m/s/s/s"),
    ParamSpec("MPC_XY_VEL_P_ACC", 1.8, 1.2, 5, REAL32, "Velocity loop gain, 1/s: the airframe's lag is its inverse"),
    ParamSpec("MPC_XY_VEL_I_ACC", 0.4, 0, 60, REAL32, "Velocity loop integral gain, 1/s/s"),
    ParamSpec("MPC_Z_VEL_P_ACC", 4, 2, 15, REAL32, "Vertical velocity loop gain, 1/s: the vertical lag is its inverse"),
    ParamSpec("SIH_KDV", 1.0, 0, 5, REAL32, "SIH airframe: linear drag, N/(m/s)"),
    ParamSpec("SIH_MASS", 1.0, 0.1, 50, REAL32, "SIH airframe: mass, kg"),
    ParamSpec("COM_SPOOLUP_TIME", 1.0, 0, 30, REAL32, "Takeoff: the motors spool up over the last this of SIM_TKOFF_DELAY_S, s"),
)

PX4_SPECS: tuple[ParamSpec, ...] = (
    # PX4's names and defaults (v1.15); SITL with SIH showed them acting as described
    ParamSpec("MIS_TAKEOFF_ALT", 2.5, 0, 80, REAL32, "Takeoff altitude above home when NAV_TAKEOFF gives none (NaN), m"),
    ParamSpec("MPC_TKO_SPEED", 1.5, 1, 5, REAL32, "Takeoff climb rate, m/s"),
    ParamSpec("MPC_TKO_RAMP_T", 3, 0, 5, REAL32, "Takeoff: the climb rate ramps up over this, s"),
    ParamSpec("MPC_LAND_SPEED", 0.7, 0.6, 5, REAL32, "Landing descent rate below 5 m, m/s"),
    ParamSpec("COM_OF_LOSS_T", 1, 0, 60, REAL32, "Offboard lost when no set-point came for, s"),
    ParamSpec("COM_OBL_RC_ACT", 0, 0, 7, INT32, "Offboard-loss action; with no RC: 3 Return, 4 Land, else Hold"),
    ParamSpec("COM_DISARM_PRFLT", 10, -1, 20, REAL32, "Disarm when armed on the ground with no takeoff for, s (< 0: never)"),
    ParamSpec("COM_DISARM_LAND", 2, -1, 20, REAL32, "Disarm this long after landing is detected, s (< 0: never)"),
    ParamSpec("SIM_MAVLINK_S", 1.76, 0, 60, REAL32, "Time after boot until PX4's MAVLink instance streams (SITL SIH: 1.76 s), s"),
    ParamSpec("SIM_LAND_DET_S", 10, 0, 60, REAL32, "Touchdown until the land detector says landed, s (PX4 SITL SIH)"),
    ParamSpec("BAT1_CAPACITY", -1, -1, 100000, REAL32, "Battery capacity, mAh (-1: unset, as PX4 SITL leaves it)"),
    ParamSpec("SIM_BATT_CURRENT", 0, 0, 1, INT32, "BATTERY_STATUS carries current and energy (PX4 SITL's SIH: 0, volts and % only)"),
    ParamSpec("BAT_LOW_THR", 0.15, 0.12, 0.5, REAL32, "Low battery at this remaining share"),
    ParamSpec("BAT_CRIT_THR", 0.07, 0.05, 0.5, REAL32, "Critical battery at this remaining share"),
    ParamSpec("BAT_EMERGEN_THR", 0.05, 0.03, 0.5, REAL32, "Emergency battery at this remaining share"),
    ParamSpec("COM_LOW_BAT_ACT", 0, 0, 3, INT32, "Battery failsafe: 0 warn, 2 land at critical, 3 return at critical and land at emergency"),
    ParamSpec("GF_ACTION", 2, 0, 5, INT32, "Geofence breach: 0 none, 1 warning, 2 hold, 3 return, 4 terminate (land here), 5 land"),
    ParamSpec("GF_MAX_HOR_DIST", 0, 0, 10000, REAL32, "Geofence: largest horizontal distance from home, m (0: off)"),
    ParamSpec("GF_MAX_VER_DIST", 0, 0, 10000, REAL32, "Geofence: largest height above home, m (0: off)"),
)
FLAVOUR_SPECS = {"ardupilot": SPECS + ARDUPILOT_DYNAMICS + ARDUPILOT_REPORTED + ARDUPILOT_RC + ARDUPILOT_FENCE + ARDUPILOT_BATTERY,
                 "px4": SPECS + PX4_DYNAMICS + PX4_SPECS}
FLAVOUR_DEFAULTS: dict[str, dict[str, float]] = {
    # the response fitted (`sim-vehicles fit`) to two flights at once: a 24-slot step flight of
    # ArduCopter 4.5.2 SITL at 5x (position at 10 Hz) and the shipped fixture's 8 m/s square
    # (docs/parity.md); the specs' defaults above are ArduCopter's own
    "ardupilot": {"WPNAV_ACCEL": 255.4, "WPNAV_ACCEL_Z": 106.0, "PSC_JERK_XY": 20.0, "PSC_JERK_Z": 10.6, "ATC_INPUT_TC": 0.3385,
                  "PSC_VELZ_P": 8.0, "MOT_SPOOL_TIME": 0.7},  # (the spool-up: 4.5.2 SITL's current ramps to hover's in 0.7 s)
    # PX4 SITL (SIH quad): estimator valid ~34 s after boot, checks pass (health all OK) ~36 s
    "px4": {"SIM_EKF_ORIGIN_S": 34, "SIM_PREARM_S": 36, "SIM_LOCAL_POS_S": 1.9, "SIM_TKOFF_DELAY_S": 4.3,
            # PX4 SITL denied the first arm "Preflight Fail: horizontal velocity unstable", and the next, in 7 of 7 runs
            # at 1x: armed 1.6 s after the first try, its checks passed
            "SIM_ARM_UNSTABLE_S": 1.2,
            "COM_OF_LOSS_T": 0.5,  # PX4 SITL's own, read back at 1x: the twin's set-point stream is 8 Hz on both
            # fitted as for ArduPilot, to PX4 SITL (SIH) at 5x: SIH's dragged airframe and PX4's PI velocity loop;
            # PX4 smooths only its own modes' set-points, so offboard velocity fits a shaper that barely acts
            "MPC_ACC_HOR": 12.58, "MPC_ACC_UP_MAX": 13.86, "MPC_JERK_AUTO": 51.97, "MPC_XY_VEL_P_ACC": 2.847, "MPC_XY_VEL_I_ACC": 1.028,
            "SIH_KDV": 1.873, "MPC_Z_VEL_P_ACC": 9.435},
}
ALL_NAMES = frozenset(s.name for specs in FLAVOUR_SPECS.values() for s in specs)


class ParamTable:
    def __init__(self, overrides: dict[str, float] | None = None, flavour: str = "ardupilot") -> None:
        self.specs = FLAVOUR_SPECS[flavour]
        self.index = {s.name: i for i, s in enumerate(self.specs)}
        self.values = {s.name: float(s.default) for s in self.specs}
        """By name, in the specs' order: a vehicle reads a few on every event, so in one dict lookup."""
        for name, v in {**FLAVOUR_DEFAULTS.get(flavour, {}), **(overrides or {})}.items():
            if name not in self.index:
                raise ValueError(f"{name} is not a parameter of the {flavour} flavour")
            self.values[name] = float(v)
        self.version = 0
        """Bumped on every change, so what is derived from the values can be cached."""

    def __len__(self) -> int:
        return len(self.specs)

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def report(self, name: str, value: float) -> None:
        """The vehicle's own update of a value it reports (a read-only statistic)."""
        if name not in self.values:
            raise KeyError(name)
        self.values[name] = float(value)
        self.version += 1

    def set(self, name: str, value: float) -> str | None:
        """Set a value; returns None on success, else the reason it was refused."""
        i = self.index.get(name)
        if i is None:
            return f"unknown parameter {name}"
        s = self.specs[i]
        if s.read_only:
            return f"{name} is read-only"
        if not math.isfinite(value) or not s.lo <= value <= s.hi:
            return f"{name} must be in [{s.lo:g}, {s.hi:g}]"
        self.values[name] = float(round(value)) if s.kind == INT32 else float(value)
        self.version += 1
        return None
