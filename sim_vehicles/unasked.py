"""What an autopilot sends that nobody asked for: boot and estimator texts, parameters it saves
itself, time synchronisation, and home and origin as they are set. Pure data and one scheduler.

The ArduPilot list is ArduCopter 4.5.2 SITL's (quad, default parameters), read off the .tlog
of a ground station that heard its boot whole (times in seconds of vehicle time after the
trigger): 26 texts and 26 parameter values in a 70 s flight, TIMESYNC every 10 s, STAT_RUNTIME
every 30 s, the ground pressure at boot and again with the EKF's origin, and HOME_POSITION with
GPS_GLOBAL_ORIGIN when the origin is set and again on arming. Without them a simulated flight
was 12 % lighter in bring-up traffic and 10 % in slot traffic than the autopilot's. The px4
flavour streams its own set (``telemetry_px4``).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

BOOT, ORIGIN, GPS, ARM, AIRBORNE = "boot", "origin", "gps", "arm", "airborne"


@dataclass(frozen=True, slots=True)
class Event:
    trigger: str
    """BOOT (t after boot), ORIGIN (the EKF's origin: SIM_EKF_ORIGIN_S), GPS (the EKF uses GPS:
    SIM_PREARM_S), ARM, AIRBORNE (first liftoff after arming)."""
    after_s: float
    kind: str
    """"text" (STATUSTEXT, info), "param" (PARAM_VALUE of ``arg``), "home" (HOME_POSITION and
    GPS_GLOBAL_ORIGIN), "field" (the field-elevation text, from home's altitude)."""
    arg: str = ""


_GYRO = ("INS_GYROFFS_X", "INS_GYROFFS_Y", "INS_GYROFFS_Z", "INS_GYR_ID", "INS_GYR1_CALTEMP", "INS_GYR2OFFS_X", "INS_GYR2OFFS_Y",
         "INS_GYR2OFFS_Z", "INS_GYR2_ID", "INS_GYR2_CALTEMP", "INS_GYR3OFFS_X", "INS_GYR3OFFS_Y", "INS_GYR3OFFS_Z", "INS_GYR3_ID")

ARDUPILOT: tuple[Event, ...] = (
    Event(BOOT, 0.0, "text", "Barometer 1 calibration complete"),
    Event(BOOT, 0.0, "text", "Barometer 2 calibration complete"),
    *(Event(BOOT, 0.0, "param", name) for name in ("BARO1_GND_PRESS", "BARO2_GND_PRESS", "INS_GYR_ID", "INS_ACC_ID", "INS_GYR2_ID",
                                                   "INS_ACC2_ID")),
    Event(BOOT, 0.5, "text", "ArduPilot Ready"),
    Event(BOOT, 0.5, "text", "AHRS: DCM active"),
    *(Event(BOOT, 0.5, "param", name) for name in _GYRO),  # the gyro calibration at boot
    Event(BOOT, 0.8, "text", "RC7: SaveWaypoint LOW"),
    Event(BOOT, 1.6, "param", "EK3_SRC1_POSXY"),
    Event(BOOT, 2.5, "text", "EKF3 IMU0 initialised"),
    Event(BOOT, 2.5, "text", "EKF3 IMU1 initialised"),
    Event(BOOT, 2.5, "text", "AHRS: EKF3 active"),
    Event(BOOT, 3.9, "text", "EKF3 IMU0 tilt alignment complete"),
    Event(BOOT, 3.9, "text", "EKF3 IMU1 tilt alignment complete"),
    Event(BOOT, 4.0, "text", "EKF3 IMU0 MAG0 initial yaw alignment complete"),
    Event(BOOT, 4.0, "text", "EKF3 IMU1 MAG0 initial yaw alignment complete"),
    Event(BOOT, 7.9, "text", "GPS 1: detected as u-blox at 230400 baud"),
    Event(ORIGIN, 0.0, "home"),
    Event(ORIGIN, 0.0, "text", "EKF3 IMU0 origin set"),
    Event(ORIGIN, 0.0, "param", "BARO1_GND_PRESS"),
    Event(ORIGIN, 0.0, "param", "BARO2_GND_PRESS"),
    Event(ORIGIN, 0.0, "field"),
    Event(ORIGIN, 0.2, "text", "EKF3 IMU1 origin set"),
    Event(GPS, -1.9, "text", "EKF3 IMU0 is using GPS"),  # said before the checks pass and the local position comes
    Event(GPS, -1.9, "text", "EKF3 IMU1 is using GPS"),
    Event(ARM, 0.0, "home"),  # home is reset where it arms
    Event(AIRBORNE, 0.0, "text", "EKF3 IMU1 MAG0 in-flight yaw alignment complete"),
    Event(AIRBORNE, 0.0, "text", "EKF3 IMU0 MAG0 in-flight yaw alignment complete"),
)
#: (period, first, what): sent for ever on the vehicle's clock, in seconds.
ARDUPILOT_PERIODIC: tuple[tuple[float, float, str], ...] = ((10.0, 8.2, "timesync"), (30.0, 28.4, "stats"))

# PX4 v1.15 SITL (SIH): its events protocol (EVENT, in bursts as its modules start and as it
# arms and flies; CURRENT_EVENT_SEQUENCE every 3 s) and MISSION_CURRENT at 1 Hz, which it goes
# on sending when asked to stop (all three unasked, none a stream it switches off)
PX4: tuple[Event, ...] = (
    Event(BOOT, 1.8, "events", "1"),
    Event(BOOT, 2.1, "events", "10"),
    Event(BOOT, 4.1, "events", "8"),
    Event(ARM, 0.0, "events", "6"),
    Event(AIRBORNE, 0.0, "events", "1"),
)
PX4_PERIODIC: tuple[tuple[float, float, str], ...] = ((3.0, 1.8, "event_sequence"), (1.0, 2.0, "mission_current"))


class Schedule:
    """The events still to come, in vehicle µs; ``due`` pops those whose time has come."""

    def __init__(self, events: tuple[Event, ...], trigger_s: dict[str, float], periodic=()) -> None:
        self._events = events
        self._heap: list[tuple[int, int, Event | str]] = []
        self._n = 0
        for trig, t in trigger_s.items():
            self.fire(trig, int(t * 1e6))
        self._periodic = {what: int(period * 1e6) for period, _, what in periodic}
        for _, first, what in periodic:
            self._push(int(first * 1e6), what)

    def _push(self, t_us: int, what) -> None:
        self._n += 1
        heapq.heappush(self._heap, (t_us, self._n, what))

    def fire(self, trigger: str, now_us: int) -> None:
        """``trigger`` happened at ``now_us``: its events fall due after it."""
        for e in self._events:
            if e.trigger == trigger:
                self._push(now_us + int(e.after_s * 1e6), e)

    def next_us(self) -> float:
        return self._heap[0][0] if self._heap else float("inf")

    def due(self, now_us: int) -> list[Event | str]:
        out = []
        while self._heap and self._heap[0][0] <= now_us:
            t, _, what = heapq.heappop(self._heap)
            out.append(what)
            if isinstance(what, str):
                self._push(t + self._periodic[what], what)
        return out


def schedule_for(flavour, p) -> "Schedule":
    """What the autopilot says unasked, and when (boot, EKF origin, GPS lock; periodic news)."""
    if flavour.name == "ardupilot":
        return Schedule(ARDUPILOT, {BOOT: 0.0, ORIGIN: p["SIM_EKF_ORIGIN_S"], GPS: p["SIM_PREARM_S"]}, ARDUPILOT_PERIODIC)
    return Schedule(PX4, {BOOT: 0.0}, PX4_PERIODIC)
