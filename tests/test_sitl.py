"""The twin against real autopilot SITL, run where one is built: MAVTWIN_PX4 names PX4's
``bin/px4`` (a px4_sitl_default build; the SIH quad needs no other simulator). It runs in a
private network namespace (``unshare -rn``), so PX4's every-interface sockets reach nothing."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PX4 = os.environ.get("MAVTWIN_PX4")


def _in_namespace(script: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(["unshare", "-rn", "bash", "-c", "ip link set lo up && " + script], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


@pytest.mark.skipif(not PX4, reason="MAVTWIN_PX4 does not name a PX4 SITL binary (build/px4_sitl_default/bin/px4)")
def test_the_twin_flies_px4_sitl_in_offboard(tmp_path):
    if shutil.which("unshare") is None:
        pytest.skip("no unshare: the PX4 SITL test needs a private network namespace")
    build = Path(PX4).resolve().parents[1]
    home = tmp_path / "home"
    home.mkdir()
    # PX4 holds /tmp/px4_lock-0 while it lives: it must not outlive the test
    script = (f"cd {build} && rm -rf rootfs/parameters*.bson; HOME={home} PX4_SIM_MODEL=sihsim_quadx ./bin/px4 -d > {tmp_path}/px4.log 2>&1 & "
              f"px4=$!; sleep 2; cd {ROOT} && {sys.executable} scripts/fly_sitl.py udpin:127.0.0.1:14540 --log {tmp_path}; rc=$?; "
              "kill $px4; sleep 1; kill -9 $px4 2>/dev/null; exit $rc")
    r = _in_namespace(script, timeout=400)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert r.returncode == 0, out
    assert out["autopilots"] == ["PX4"] and out["guided_throughout"] == [True]
    assert out["moved_north_m"][0] > 10.0  # 10 slots at 2 m/s: PX4 lags its set-point, but flies it
    assert out["home_error_m"][0] < 1.0
    assert out["energy_unreported"]  # SIH reports no energy counter or current: named, not guessed
