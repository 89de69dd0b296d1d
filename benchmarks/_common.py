"""Shared helpers for the benchmarks: launching a fleet and finding free loopback ports."""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.1"


def free_base_port(n: int, start: int = 30000) -> int:
    p = start
    while p < 60000:
        socks = []
        try:
            for port in range(p - 1, p + n):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind((HOST, port))
            return p
        except OSError:
            p += n + 1
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no free port range")


def launch_fleet(count: int, base_port: int, *extra: str, core: int | None = None) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "sim_vehicles", "--count", str(count), "--base-port", str(base_port), *extra]
    pre = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=pre)
    line = proc.stdout.readline()
    if not line.startswith("sim-vehicles:"):
        proc.kill()
        raise RuntimeError(f"fleet failed: {proc.stderr.read()}")
    return proc


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


def median(xs):
    return statistics.median(xs)
