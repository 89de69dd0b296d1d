"""Launch a sim_vehicles fleet as a child process and stop it cleanly.

The twin never imports the simulator: it starts it as a program and meets it on the wire.
"""

from __future__ import annotations

import json
import subprocess
import sys


class FleetProcess:
    def __init__(self, count: int, base_port: int, *extra: str) -> None:
        cmd = [sys.executable, "-m", "sim_vehicles", "--count", str(count), "--base-port", str(base_port), *extra]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        banner = self.proc.stdout.readline()
        if not banner.startswith("sim-vehicles:"):
            err = self.proc.stderr.read().strip()
            self.proc.kill()
            raise RuntimeError(f"the simulated fleet did not start: {err or banner!r}")
        self.banner = banner.strip()
        self.urls = [f"udpout:127.0.0.1:{base_port + k}" for k in range(count)]

    def stop(self) -> dict:
        """Stop the fleet; returns its frame counters (the JSON it prints on exit)."""
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            _, err = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
        lines = [ln for ln in err.strip().splitlines() if ln.startswith("{")]
        return json.loads(lines[-1]) if lines else {}

    def __enter__(self) -> FleetProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
