"""Launch a sim_vehicles fleet as a child process on free loopback ports, and stop it.

The twin never imports the simulator: it starts it as a program and meets it on the wire.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

from mavtwin.errors import UserError

HOST = "127.0.0.1"
_cursor = [20000 + (os.getpid() * 97) % 30000]


def free_udp_range(n: int, host: str = HOST) -> int:
    """A P such that UDP P-1..P+n-1 are free now (P-1 for the lockstep clock).

    Successive calls in one process never return overlapping ranges, even once the ports
    found by an earlier call are released.
    """
    for _ in range(4000):
        p = _cursor[0] + 1
        _cursor[0] = p + n + 1 if p + n + 1 < 60000 else 20000
        socks = []
        try:
            for port in range(p - 1, p + n):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind((host, port))
            return p
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise UserError(f"no {n + 1} free consecutive UDP ports on {host}")


class FleetProcess:
    """``with FleetProcess(4, "--lockstep") as fleet: ... fleet.url(1) ...``"""

    TRIES = 3
    """Launches on fresh free ports when the ports found free were taken before the fleet bound
    them (another process's ephemeral port, between the check and the bind)."""

    def __init__(self, count: int, *extra: str, base_port: int | None = None, preexec_fn=None) -> None:
        self.count = count
        for attempt in range(1 if base_port is not None else self.TRIES):
            self.base_port = base_port if base_port is not None else free_udp_range(count)
            self.clock_port = self.base_port - 1
            cmd = [sys.executable, "-m", "sim_vehicles", "--count", str(count), "--base-port", str(self.base_port),
                   "--stop-on-stdin-eof", *extra]
            # stdin is a pipe only this process holds: if it dies, even by SIGKILL, the fleet stops
            self.proc = subprocess.Popen(
                cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn
            )
            banner = self.proc.stdout.readline()
            if banner.startswith("sim-vehicles:"):
                break
            err = self.proc.stderr.read().strip()
            self.proc.kill()
            self.proc.wait()
            if "Address already in use" not in err or base_port is not None or attempt == self.TRIES - 1:
                raise UserError(f"the simulated fleet did not start: {err or banner!r}")
        self.banner = banner.strip()
        self.summary: dict = {}

    def url(self, k: int) -> str:
        """pymavlink-style URL of vehicle k (1-based)."""
        return f"udpout:{HOST}:{self.base_port + k - 1}"

    @property
    def clock_url(self) -> str:
        """URL of the lockstep clock component (a ``--lockstep`` fleet only)."""
        return f"udpout:{HOST}:{self.clock_port}"

    @property
    def urls(self) -> list[str]:
        return [self.url(k) for k in range(1, self.count + 1)]

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self) -> dict:
        """Stop the fleet; returns its frame counters (the JSON line it prints on exit)."""
        if self.proc.returncode is not None and self.summary:
            return self.summary
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            _, err = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
        self.summary = {}
        for ln in (err or "").splitlines():
            if ln.startswith("{"):
                try:
                    self.summary = json.JSONDecoder().raw_decode(ln)[0]  # the summary, whatever follows it
                except ValueError:
                    continue
        return self.summary

    def __enter__(self) -> FleetProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
