"""The MAVSDK offboard script a PX4 user runs first: health, arm, take off, offboard leg, land.

It connects, waits for health_all_ok and the pre-arm checks (is_armable), arms, takes off to --alt (set_takeoff_altitude, then
takeoff), flies --speed m/s north in OFFBOARD for --seconds, lands and waits for the disarm.
Every step goes to stdout as one JSON line with the seconds since the step began; the last
line is the summary. Point it at PX4 SITL (``udpin://0.0.0.0:14540``) or at
``sim-vehicles --flavour px4 --gcs udpout:127.0.0.1:14540`` and compare the two.

    .venv/bin/python scripts/mavsdk_offboard.py [--url udpin://127.0.0.1:14540] [--alt 5]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action, ActionError
from mavsdk.plugins.offboard import Offboard, VelocityNedYaw
from mavsdk.plugins.telemetry import Telemetry


def say(**kw) -> None:
    print(json.dumps(kw), flush=True)


def wait(what: str, cond, timeout: float, t0: float) -> float:
    """Poll ``cond`` until true; the seconds since ``t0`` at that moment. TimeoutError past ``timeout``."""
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"{what}: not within {timeout:.0f} s")
        time.sleep(0.05)
    return round(time.monotonic() - t0, 2)


def mode(tel: Telemetry) -> str:
    fm = tel.flight_mode()
    return getattr(fm, "name", str(fm))


def retry(fn, tries: int = 20, pause: float = 0.5):
    for i in range(tries):
        try:
            return fn()
        except Exception:
            if i == tries - 1:
                raise
            time.sleep(pause)


def fly(url: str, alt: float, speed: float, seconds: float, timeout: float, settle: float = 3.0, speedup: float = 1.0) -> dict:
    """Durations are the vehicle's: at --speedup S (SITL's, the simulator's) each wall wait is
    1/S of it and each measured time S times the wall's."""
    k = 1.0 / speedup
    seconds, settle = seconds * k, settle * k

    def vt(wall_s: float) -> float:  # wall seconds as the vehicle's
        return round(wall_s * speedup, 2)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(url)
        t0 = time.monotonic()
        wait("a vehicle", lambda: sdk.system_count() > 0, timeout, t0)
        system = sdk.get_systems()[0]
        tel, action, offboard = Telemetry(system), Action(system), Offboard(system)
        out: dict = {"health_all_ok_s": vt(wait("health_all_ok", tel.health_all_ok, timeout, t0))}
        # health_all_ok leaves out the pre-arm checks: wait for those too, or arm() may fail
        out["armable_s"] = vt(wait("armable", lambda: tel.health().is_armable, timeout, t0))
        say(step="healthy", t=out["health_all_ok_s"], armable_t=out["armable_s"])
        for tries in range(1, 6):  # PX4 may still refuse for a moment (its velocity settling): again, as a GCS does
            try:
                action.arm()
                break
            except ActionError as exc:
                if tries == 5 or "DENIED" not in str(exc):
                    raise
                say(step="arm refused", reason=str(exc))
                time.sleep(0.5 / speedup)
        say(step="armed", t=wait("armed", tel.armed, timeout, time.monotonic()))
        action.set_takeoff_altitude(alt)
        t0 = time.monotonic()
        action.takeoff()
        out["takeoff_4_5m_s"] = vt(wait("4.5 m", lambda: tel.position().relative_altitude_m >= alt - 0.5, timeout, t0))
        time.sleep(settle)  # at the takeoff altitude
        out["takeoff_alt_m"] = round(tel.position().relative_altitude_m, 2)
        say(step="took off", alt_m=out["takeoff_alt_m"], mode=mode(tel))
        start = tel.position_velocity_ned().position
        offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))  # a set-point before start, as PX4 needs
        offboard.start()
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            offboard.set_velocity_ned(VelocityNedYaw(speed, 0.0, 0.0, 0.0))
            time.sleep(0.05 * k)
        pv = tel.position_velocity_ned()
        out["offboard_mode"] = mode(tel)
        out["offboard_north_m"] = round(pv.position.north_m - start.north_m, 2)
        out["offboard_end_speed_mps"] = round(math.hypot(pv.velocity.north_m_s, pv.velocity.east_m_s), 2)
        offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
        offboard.stop()
        time.sleep(settle * 2 / 3)
        out["offboard_overshoot_m"] = round(tel.position_velocity_ned().position.north_m - start.north_m - out["offboard_north_m"], 2)
        say(step="offboard", overshoot_m=out["offboard_overshoot_m"], north_m=out["offboard_north_m"], end_speed_mps=out["offboard_end_speed_mps"], mode=out["offboard_mode"])
        t0 = time.monotonic()
        retry(action.land)
        out["land_on_ground_s"] = vt(wait("on the ground", lambda: not tel.in_air(), timeout, t0))
        out["land_disarmed_s"] = vt(wait("disarmed", lambda: not tel.armed(), timeout, t0))
        out["mode_after_landing"] = mode(tel)
        say(step="landed", on_ground_s=out["land_on_ground_s"], disarmed_s=out["land_disarmed_s"], mode=out["mode_after_landing"])
        return out
    finally:
        sdk.destroy()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--url", default="udpin://127.0.0.1:14540", help="MAVSDK connection URL")
    p.add_argument("--alt", type=float, default=5.0, help="takeoff altitude, m")
    p.add_argument("--speed", type=float, default=2.0, help="offboard speed north, m/s")
    p.add_argument("--seconds", type=float, default=5.0, help="offboard leg, s")
    p.add_argument("--timeout", type=float, default=90.0, help="give up on a step after, wall s")
    p.add_argument("--speedup", type=float, default=1.0, help="the vehicle's speedup: durations are its time, not the wall's")
    p.add_argument("--settle", type=float, default=3.0, help="wait after the takeoff, s (and 2/3 of it after the leg, for the overshoot)")
    a = p.parse_args(argv)
    try:
        if not a.speedup > 0:
            raise ValueError(f"--speedup must be > 0, not {a.speedup}")
        say(summary=fly(a.url, a.alt, a.speed, a.seconds, a.timeout, a.settle, a.speedup))
    except Exception as exc:  # a step that failed: say which, in one line
        say(error=f"{type(exc).__name__}: {exc}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
