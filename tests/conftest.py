"""Fixtures: a real sim_vehicles process on free loopback ports, and pymavlink clients."""

from __future__ import annotations

import os
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")  # pymavlink's mavutil reads this at import
from pymavlink import mavutil  # noqa: E402

from mavtwin.twin.launch import HOST, FleetProcess, free_udp_range  # noqa: E402, F401  (HOST: for the tests)
from sim_vehicles.wire.dialect import command_long  # noqa: E402

QUICK_BOOT_PARAMS = {"SIM_EKF_ORIGIN_S": 1.0, "SIM_PREARM_S": 2.0, "SIM_LOCAL_POS_S": 1.0, "SIM_TKOFF_DELAY_S": 0.0,
                     "SIM_ARM_UNSTABLE_S": 0.0}
"""Most tests boot and take off quickly; ArduCopter SITL's 18 s, 41.5 s and 41.5 s to origin, checks
and local position, and its 2.4 s spool-up before a takeoff climbs (the defaults), are tested on
their own."""
QUICK_BOOT = ",".join(f"{k}={v:g}" for k, v in QUICK_BOOT_PARAMS.items())


def quick_vehicle(*args, params=None, **kw):
    """An in-process simulator vehicle with the quick boot (a test's own params win)."""
    from sim_vehicles.vehicle import Vehicle

    return Vehicle(*args, params={**QUICK_BOOT_PARAMS, **(params or {})}, **kw)


def namespaces_refused() -> str | None:
    """Why this machine refuses a private network namespace (``unshare -rn``), or None. Docker
    and Ubuntu 24.04's default refuse user namespaces; the tests that need one then skip."""
    import shutil
    import subprocess

    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "needs unshare and ip (util-linux, iproute2)"
    r = subprocess.run(["unshare", "-rn", "ip", "link", "set", "lo", "up"], capture_output=True, text=True)
    return None if r.returncode == 0 else f"unshare -rn: {r.stderr.strip() or f'exit {r.returncode}'}"


def free_port() -> int:
    return free_udp_range(1)


@pytest.fixture
def fleet_factory():
    made: list[FleetProcess] = []

    def make(count: int = 1, *args: str, base_port: int | None = None) -> FleetProcess:
        # a quick boot (ArduCopter's is 20 s to a position estimate, 42 s to pre-arm): a test's
        # own --param comes later and wins
        f = FleetProcess(count, "--param", QUICK_BOOT, *args, base_port=base_port)
        made.append(f)
        return f

    yield make
    for f in made:
        f.stop()


def connect(url: str, source_system: int = 255, source_component: int = 190):
    """A pymavlink ground-station connection that has seen the vehicle's heartbeat."""
    conn = mavutil.mavlink_connection(url, source_system=source_system, source_component=source_component, dialect="ardupilotmega")
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcComponent() == 1:
            return conn
    conn.close()
    raise TimeoutError(f"no heartbeat from {url}")


def wait_msg(conn, mtype, timeout: float = 5.0, cond=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=mtype, blocking=True, timeout=max(0.01, deadline - time.monotonic()))
        if msg is not None and (cond is None or cond(msg)):
            return msg
    raise TimeoutError(f"no {mtype} within {timeout}s")


def command(conn, cmd: int, *params: float, target: int = 1, timeout: float = 3.0, tries: int = 3):
    """COMMAND_LONG and its COMMAND_ACK (retried as a GCS does; ``tries=1`` for a command that
    must not be sent twice, such as a pack swap while the twin may arm on the new pack)."""
    for _ in range(tries):
        conn.mav.send(command_long(target, cmd, *params))
        try:
            # a vehicle sends every ACK to all its peers: take only the one addressed to us
            return wait_msg(conn, "COMMAND_ACK", timeout / tries, lambda a: a.command == cmd and a.target_system in (0, conn.source_system))
        except TimeoutError:
            continue
    raise TimeoutError(f"no COMMAND_ACK for {cmd}")


def latest(conn, mtype, timeout: float = 5.0, cond=None):
    """The newest queued message of a type (drains older ones), waiting if none is queued."""
    last = None
    while True:
        msg = conn.recv_match(type=mtype, blocking=False)
        if msg is None:
            break
        if cond is None or cond(msg):
            last = msg
    return last if last is not None else wait_msg(conn, mtype, timeout, cond)


def arm_with_retry(conn, timeout: float = 10.0) -> float:
    """Arm as a careful GCS does: retry while pre-arm checks fail. Returns seconds taken."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if command(conn, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0:
            return time.monotonic() - t0
        time.sleep(0.25)
    raise TimeoutError("vehicle refused to arm")


def drain(conn) -> int:
    """Discard whatever is queued; returns how many messages that was."""
    n = 0
    while conn.recv_match(blocking=False) is not None:
        n += 1
    return n


def write_world(tmp_path, body: str, twin: str = 'physical_rates = "reported"'):
    """A scenario file: the paper with this [twin] line and this [world] section."""
    import textwrap

    f = tmp_path / "w.toml"
    f.write_text(f'base = "paper"\n[twin]\n{twin}\n[world]\n{textwrap.dedent(body)}')
    return f
