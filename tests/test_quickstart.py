"""The README's quickstarts (a) and (b) run exactly as written: every line of their blocks,
`source .venv/bin/activate` included, in a private network namespace (`unshare -rn`), where
their fixed ports (14550, 14559-14561) collide with nothing, from a folder that holds only
links to the checkout's `.venv` and `tests`."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import namespaces_refused

ROOT = Path(__file__).resolve().parents[1]
VENV = Path(sys.executable).parent.parent


def block(marker: str) -> list[str]:
    """The lines of the ```sh block that follows ``<!-- marker -->`` in the README."""
    text = (ROOT / "README.md").read_text()
    start = text.index("```sh\n", text.index(f"<!-- {marker} -->")) + len("```sh\n")
    return [line for line in text[start:text.index("```", start)].splitlines() if line.strip()]


DRIVER = r'''
import subprocess, sys, threading, time
from pathlib import Path
fleet_cmd, watch_cmd, train_cmds, replay_cmds = eval(sys.argv[1])
def sh(lines): return ["bash", "-c", " && ".join(lines)]
subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
out = {}
fleet = subprocess.Popen(sh(fleet_cmd), stdout=open("fleet.log", "w"), stderr=subprocess.STDOUT)
watch = subprocess.Popen(sh(watch_cmd), stdin=subprocess.PIPE, stdout=open("watch.log", "w"), stderr=subprocess.STDOUT)
def wait_for(path, text, timeout=30):
    end = time.monotonic() + timeout
    while time.monotonic() < end and text not in Path(path).read_text():
        time.sleep(0.1)
wait_for("fleet.log", "sim-vehicles:")
wait_for("watch.log", "Waiting for heartbeat")  # MAVProxy bound: it hears the fleet from the first advance
train = subprocess.run(sh(train_cmds), capture_output=True, text=True, timeout=600)
out["a"] = (train.returncode, train.stdout, train.stderr[-2000:])
watch.kill(); fleet.terminate(); fleet.wait(10); watch.wait(10)
# (b), with a ground station listening on 14550 for the served log
sys.path.insert(0, ".")
import os; os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil
gcs = mavutil.mavlink_connection("udpin:127.0.0.1:14550")
heard = []
def listen():
    end = time.monotonic() + 120
    while time.monotonic() < end:
        msg = gcs.recv_match(blocking=True, timeout=1)
        if msg is None and heard:
            return
        if msg is not None:
            heard.append(msg.get_type())
t = threading.Thread(target=listen); t.start()
replay = subprocess.run(sh(replay_cmds), capture_output=True, text=True, timeout=600)
t.join()
out["b"] = (replay.returncode, replay.stdout, replay.stderr[-2000:], len(heard), sorted(set(heard)))
print(repr(out))
'''


def test_the_readmes_quickstarts_run_as_written(tmp_path):
    refused = namespaces_refused()
    if refused:
        pytest.skip(f"the quickstarts' fixed ports need a private network namespace, which this machine refuses ({refused})")
    (tmp_path / ".venv").symlink_to(VENV)
    (tmp_path / "tests").symlink_to(ROOT / "tests")
    args = repr((block("quickstart-a:fleet"), block("quickstart-a:watch"), block("quickstart-a:train"), block("quickstart-b")))
    r = subprocess.run(["unshare", "-rn", sys.executable, "-c", DRIVER, args], cwd=tmp_path, capture_output=True, text=True,
                       timeout=900, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr[-3000:]
    out = eval(r.stdout.strip().splitlines()[-1])
    code, stdout, stderr = out["a"]
    assert code == 0, stderr
    assert "physical-space return" in stdout and "utility U" in stdout and "report: runs/quickstart/report.md" in stdout, stdout
    assert "logs: runs/quickstart/tlog/evaluate-001" in stdout
    for f in ("report.md", "convergence.png", "trajectory.png", "checkpoint.pt", "result.json"):
        assert (tmp_path / "runs" / "quickstart" / f).is_file(), f
    assert "Detected vehicle 1:1" in (tmp_path / "watch.log").read_text()  # MAVProxy watched the training fleet
    assert "sim-vehicles: 2 ardupilot vehicles" in (tmp_path / "fleet.log").read_text()
    code, stdout, stderr, heard, kinds = out["b"]
    assert code == 0, stderr
    assert "leg 1:" in stdout and "slots on the scenario's grid" in stdout and (tmp_path / "runs" / "replay" / "trajectories.png").is_file()
    assert "served" in stderr and heard > 1000 and "GLOBAL_POSITION_INT" in kinds, (heard, kinds, stderr)
