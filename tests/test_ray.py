"""`mavtwin reproduce --ray` on a real Ray cluster: a local head started inside a private
network namespace (its own loopback only, so Ray's every-interface listeners reach nobody),
giving the same numbers as the local process pool."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import namespaces_refused

pytest.importorskip("ray", reason="Ray is not installed: scripts/test.sh -m slow installs mavtwin[ray] (MAVTWIN_EXTRAS=test,ray scripts/setup_env.sh)")

BIN = Path(sys.executable).parent
SMALL = ["--quick", "--steps", "6400"]


@pytest.mark.slow
def test_reproduce_on_a_ray_cluster_gives_the_process_pools_numbers(tmp_path):
    refused = namespaces_refused()
    if refused:
        pytest.skip(f"this machine refuses user namespaces ({refused}), so a Ray head cannot be kept private")
    (tmp_path / "home").mkdir()  # Ray writes ~/.ray (its auth token): not the user's
    script = tmp_path / "in_namespace.sh"
    script.write_text(f"""set -euo pipefail
ip link set lo up
export HOME={tmp_path / 'home'} RAY_USAGE_STATS_ENABLED=0
{BIN / 'ray'} get-auth-token --generate > /dev/null  # Ray 2.61 starts no head without a token; it stays in that HOME
port=$({sys.executable} -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
{BIN / 'ray'} start --head --num-cpus=2 --include-dashboard=false --node-ip-address=127.0.0.1 --port=$port > {tmp_path / 'ray_start.log'} 2>&1
trap '{BIN / 'ray'} stop --force > /dev/null 2>&1' EXIT
ss -ltnH > {tmp_path / 'listening.txt'}
{sys.executable} -m mavtwin reproduce {' '.join(SMALL)} --ray 127.0.0.1:$port --out {tmp_path / 'ray'}
""")
    r = subprocess.run(["unshare", "-rn", "bash", str(script)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stderr[-3000:], (tmp_path / "ray_start.log").read_text()[-2000:] if (tmp_path / "ray_start.log").exists() else "")
    print(r.stderr[-1500:])
    listening = (tmp_path / "listening.txt").read_text().splitlines()
    assert len(listening) >= 3  # Ray's head really listened, inside the namespace
    summary = (tmp_path / "ray" / "summary.md").read_text()
    assert "on Ray at 127.0.0.1:" in summary
    p = subprocess.run([sys.executable, "-m", "mavtwin", "reproduce", *SMALL, "--workers", "2", "--out", str(tmp_path / "pool")],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]

    def runs(name):
        m = json.loads((tmp_path / name / "measurements.json").read_text())
        return sorted(((r["physical"], r["delta"], r["noise_model"], r["seed"]), r["physical_return"], tuple(r["curve"]))
                      for r in m["runs"])

    ray_runs, pool_runs = runs("ray"), runs("pool")
    assert len(ray_runs) >= 20 and ray_runs == pool_runs
