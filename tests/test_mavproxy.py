"""MAVProxy, an independent ground station, flies a 3-vehicle fleet headless from stdin."""

import os
import queue
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import HOST, free_port

from sim_vehicles.params import FLAVOUR_SPECS

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")
pytestmark = pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy not installed (scripts/setup_env.sh installs it)")


class MavProxy:
    def __init__(self, master: str, workdir: Path) -> None:
        self.tlog = workdir / "mavproxy.tlog"
        self.proc = subprocess.Popen(
            [sys.executable, MAVPROXY, f"--master={master}", f"--logfile={self.tlog}", f"--state-basedir={workdir}", '--cmd=set param_ftp 0'],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=workdir,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip())

    def expect(self, text: str, timeout: float = 15.0) -> str:
        deadline = time.monotonic() + timeout
        for line in self.seen:
            if text in line:
                self.seen.remove(line)
                return line
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if text in line:
                return line
            self.seen.append(line)
        raise AssertionError(f"MAVProxy never printed {text!r}; it printed:\n" + "\n".join(self.seen[-40:]))

    def send(self, cmd: str) -> None:
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()

    def printed(self) -> list[str]:
        """Every line it printed so far that no expect() took."""
        while True:
            try:
                self.seen.append(self.lines.get_nowait())
            except queue.Empty:
                return list(self.seen)

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.send("exit")
                self.proc.stdin.close()
                self.proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()


def test_mavproxy_flies_the_fleet(fleet_factory, tmp_path):
    port = free_port()
    fleet = fleet_factory(3, "--out", f"udpout:{HOST}:{port}")
    mp = MavProxy(f"udpin:{HOST}:{port}", tmp_path)
    try:
        for k in (1, 2, 3):
            mp.expect(f"Detected vehicle {k}:1")
        mp.expect(f"Received {len(FLAVOUR_SPECS['ardupilot'])} parameters")
        # MAVProxy asks every detected vehicle for streams when the rate setting changes
        mp.send("set streamrate 5")
        mp.send("vehicle 2")
        mp.expect("Set vehicle 2")
        mp.send("mode GUIDED")
        mp.expect("DO_SET_MODE: ACCEPTED")
        # pre-arm checks pass 2 s after boot; retry as a pilot would
        for _ in range(10):
            mp.send("arm throttle")
            line = mp.expect("COMPONENT_ARM_DISARM:")
            if "ACCEPTED" in line:
                break
            time.sleep(0.5)
        mp.expect("ARMED")
        mp.send("takeoff 5")
        mp.expect("NAV_TAKEOFF: ACCEPTED")
        time.sleep(6.0)  # the climb to 5 m, jerk-limited as ArduCopter's (WPNAV_ACCEL_Z, PSC_JERK_Z)
        # SYS_STATUS carries ArduCopter's bits: a geofence present, not enabled, healthy
        # (MAVProxy says "fence present", as it does for ArduCopter, and never "fence breach")
        printed = mp.printed()
        assert "fence present" in printed and not [ln for ln in printed if "breach" in ln], printed
    finally:
        mp.close()
    assert fleet.alive()
    # read MAVProxy's own .tlog back with pymavlink
    log = mavutil.mavlink_connection(str(mp.tlog), dialect="ardupilotmega")
    systems, alts, acks = set(), [], []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
            systems.add(msg.get_srcSystem())
        elif msg.get_type() == "GLOBAL_POSITION_INT" and msg.get_srcSystem() == 2:
            alts.append(msg.relative_alt / 1000)
        elif msg.get_type() == "COMMAND_ACK" and msg.get_srcSystem() == 2:
            acks.append((msg.command, msg.result))
    assert systems == {1, 2, 3}
    assert max(alts) > 4.5  # vehicle 2 climbed to the 5 m takeoff altitude
    assert (mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0) in acks
    # the MAVProxy-written log replays: same vehicles, the climb, no bytes skipped
    from mavtwin.model.scenario import load
    from mavtwin.tlog.replay import summarise
    from sim_vehicles.wire.tlog_read import read

    replayed, _, _ = summarise(read(mp.tlog), load("paper"))
    assert replayed["skipped"] == [] and replayed["frames"] > 100
    by_id = {v["sysid"]: v for v in replayed["vehicles"]}
    assert set(by_id) == {1, 2, 3} and by_id[2]["max_alt_m"] > 4.5
    assert by_id[2]["to_vehicle"]["by_type"]["COMMAND_LONG"] >= 3  # mode, arm, takeoff from MAVProxy
