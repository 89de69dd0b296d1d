"""Fuzz harness: hostile frames at every vehicle port and at the twin's own port, while clean
clients check that streams and commands keep working.

Targets: a 2-vehicle fleet (vehicle ports P, P+1) watched by pymavlink ground stations, and
a twin (``PhysicalFleet`` on ``udpin``) mirroring a third vehicle that streams to it and
measures a world (``--world paper-shadowed``), whose rate reports the twin asks for. The
twin's port also gets forged rate reports from that vehicle's payload component with hostile
contents (NaN, negative rates, wrong user counts, out-of-range indices, far-future stamps). The
frames: bit-flipped, truncated, spliced, oversized (up to 2000 bytes) and length-lying
mutations of valid frames; random bytes; and well-formed frames of every dialect type from
random systems aimed at a foreign system id (a well-formed frame aimed at the vehicle is a
genuine command: tests/test_fuzz.py drives those through the vehicle core in-process).
Pass: no process dies, no handler error, every clean command is answered, the clean
streams hold their rate, the twin's mirror keeps moving, its rate reports keep coming whole,
and no rate it holds is ever non-finite or negative.

The clean clients keep MAVLink's command protocol: one command in flight each, resent
(confirmation + 1) when no COMMAND_ACK comes within ``ACK_TIMEOUT_S``, at most ``TRIES``
times. Under a flood on a loaded host the kernel can drop a datagram at a full socket, as on
any UDP link, and a ground station resends; ``command_retries`` and ``kernel_drops`` (Linux,
from /proc/net/udp) say how often that happened.

    .venv/bin/python scripts/fuzz.py [--frames 100000] [--seed 0] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MAVLINK20", "1")

import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from mavtwin.link.session import SessionConfig  # noqa: E402
from mavtwin.twin.fleet import PhysicalFleet  # noqa: E402
from mavtwin.twin.launch import HOST, FleetProcess, free_udp_range  # noqa: E402
from sim_vehicles.fuzz import mutate, random_frames, rate_report_frames  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402

SPEEDUP = 2.0
STREAM_HZ = 10.0
ACK_TIMEOUT_S = 0.5
TRIES = 3
COMMAND_EVERY_S = 0.25


def _kernel_drops(ports: list[int]) -> dict[int, int] | None:
    """Datagrams the kernel dropped at these local UDP ports (a full receive buffer)."""
    try:
        rows = Path("/proc/net/udp").read_text().splitlines()[1:]
    except OSError:
        return None
    drops = {p: 0 for p in ports}
    for row in rows:
        f = row.split()
        port = int(f[1].rsplit(":", 1)[1], 16)
        if port in drops:
            drops[port] += int(f[-1])
    return drops


class _Commander:
    """One ground station's command protocol: one command in flight, resent on timeout."""

    def __init__(self, conn) -> None:
        self.conn, self.asked, self.answered, self.retries = conn, 0, 0, 0
        self.sent_at: float | None = None
        self.tries = 0

    def _send(self, now: float) -> None:
        self.conn.mav.command_long_send(self.conn.target_system, 1, m.MAV_CMD_REQUEST_MESSAGE, self.tries,
                                        m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        self.sent_at, self.tries = now, self.tries + 1

    def ask(self, now: float) -> None:
        if self.sent_at is None:
            self.asked, self.tries = self.asked + 1, 0
            self._send(now)

    def on_ack(self) -> None:
        if self.sent_at is not None:
            self.answered, self.sent_at = self.answered + 1, None

    def poll(self, now: float) -> None:
        if self.sent_at is None or now - self.sent_at < ACK_TIMEOUT_S:
            return
        if self.tries < TRIES:
            self.retries += 1
            self._send(now)
        else:  # given up: it stays unanswered, and the run fails
            self.sent_at = None


def _gcs(url: str):
    c = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect="ardupilotmega")
    for _ in range(50):
        c.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        if c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2) is not None:
            break
    c.mav.command_long_send(0, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                            m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / STREAM_HZ, 0, 0, 0, 0, 0)
    return c


def run(frames: int, seed: int = 0, min_seconds: float = 5.0) -> dict:
    """``min_seconds``: spread the frames over at least this long, so the stream checks see
    whole seconds of vehicle time."""
    rng = random.Random(seed)
    seeds = random_frames(rng, 400, target_system=77)
    foreign = random_frames(rng, 400, target_system=78)
    forged = rate_report_frames(rng, 400, sysid=1, n_users=100)
    quick = ("--param", "SIM_EKF_ORIGIN_S=0,SIM_LOCAL_POS_S=0")  # position from boot: the mirror must move while fuzzed
    fleet = FleetProcess(2, "--speedup", str(SPEEDUP), *quick)
    twin_port = free_udp_range(1)
    lone = FleetProcess(1, "--speedup", str(SPEEDUP), *quick, "--gcs", f"udpout:{HOST}:{twin_port}", "--world", "paper-shadowed")
    twin = PhysicalFleet([f"udpin:{HOST}:{twin_port}"], None, SessionConfig(streams_hz=((m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, STREAM_HZ),),
                                                                            report_users=100))
    sane = [True]
    clients = [_gcs(fleet.url(k)) for k in (1, 2)]
    for k, c in enumerate(clients, 1):
        c.target_system = k
    targets = [(HOST, fleet.base_port), (HOST, fleet.base_port + 1), (HOST, twin_port)]
    sent = [0, 0, 0]
    got = [0, 0]
    cmds = [_Commander(c) for c in clients]
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    time.sleep(1.0)  # the first report has come: the session turned them off, as a bring-up does
    twin.begin_slots()  # and on, as the first slot does
    mirror0 = twin.sessions[0].mirror.position_ms
    report0 = twin.sessions[0].mirror.report_ms
    for c in clients:
        while c.recv_match(blocking=False) is not None:
            pass
    t0 = time.monotonic()
    next_cmd = t0

    def service() -> float:
        """Read every clean client's input and resend what timed out; the time now."""
        for j, c in enumerate(clients):
            while (msg := c.recv_match(blocking=False)) is not None:
                if msg.get_type() == "LOCAL_POSITION_NED":
                    got[j] += 1
                elif msg.get_type() == "COMMAND_ACK" and msg.command == m.MAV_CMD_REQUEST_MESSAGE and msg.target_system == 255:
                    cmds[j].on_ack()
        now = time.monotonic()
        for cmd in cmds:
            cmd.poll(now)
        return now

    try:
        while sum(sent) < frames:
            for _ in range(64):
                r = rng.random()
                i = rng.randrange(3)
                if i == 2 and r < 0.2:  # the twin's port: forged rate reports too
                    data = rng.choice(forged)
                else:
                    data = mutate(rng, rng.choice(seeds)) if r < 0.75 else rng.choice(foreign) if r < 0.95 else rng.randbytes(rng.randrange(1, 2000))
                raw.sendto(data, targets[i])
                sent[i] += 1
            now = service()
            held = twin.sessions[0].mirror.reports.rates
            sane[0] = sane[0] and (held is None or bool(np.all(np.isfinite(held)) and np.all(held >= 0)))
            if now >= next_cmd:
                next_cmd += COMMAND_EVERY_S
                for cmd in cmds:
                    cmd.ask(now)
            ahead = sum(sent) * min_seconds / frames - (time.monotonic() - t0)
            time.sleep(max(0.002, ahead))
        wall = time.monotonic() - t0
        while any(cmd.sent_at is not None for cmd in cmds):  # the last commands' tries run out
            service()
            time.sleep(0.01)
        drops = _kernel_drops([p for _, p in targets])
        mirror_moved_ms = twin.sessions[0].mirror.position_ms - mirror0
        reports_moved_ms = twin.sessions[0].mirror.report_ms - report0
        report_drops = dict(twin.sessions[0].mirror.reports.bad)
        twin_rejects = dict(twin.sessions[0].codec.rejects.by_reason)
        twin_unknown = twin.sessions[0].traffic.unknown_system
    finally:
        for c in clients:
            c.close()
        twin.close(land=False)
        alive = fleet.alive() and lone.alive()
        summaries = [fleet.stop(), lone.stop()]
    vehicles = summaries[0]["vehicles"]
    out = {
        "frames": sum(sent), "frames_per_target": {"vehicle 1": sent[0], "vehicle 2": sent[1], "twin": sent[2]},
        "seconds": wall, "crashes": int(not alive) + len(summaries[0]["handler_errors"]) + len(summaries[1]["handler_errors"]),
        "handler_errors": summaries[0]["handler_errors"] + summaries[1]["handler_errors"],
        "rejected": {f"vehicle {v['sysid']}": {**v["rejected"], **{k: n for k, n in v["ignored"].items() if k == "foreign_target"}} for v in vehicles},
        "twin_rejected": {**twin_rejects, "unknown_system": twin_unknown},
        "clean_stream_hz": [g / (wall * SPEEDUP) for g in got], "stream_hz_asked": STREAM_HZ,
        "commands_asked": sum(c.asked for c in cmds), "commands_answered": sum(c.answered for c in cmds),
        "command_retries": sum(c.retries for c in cmds), "kernel_drops": drops,
        "twin_mirror_advanced_s": mirror_moved_ms / 1000, "vehicle_seconds": wall * SPEEDUP,
        "twin_reports_advanced_s": reports_moved_ms / 1000, "twin_report_drops": report_drops, "twin_rates_sane": sane[0],
    }
    out["ok"] = (out["crashes"] == 0 and out["commands_answered"] == out["commands_asked"] and all(0.9 * STREAM_HZ <= hz <= 1.1 * STREAM_HZ for hz in out["clean_stream_hz"])
                 and out["twin_mirror_advanced_s"] > 0.8 * out["vehicle_seconds"]
                 and out["twin_reports_advanced_s"] > 0.8 * out["vehicle_seconds"] and out["twin_rates_sane"])
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--min-seconds", type=float, default=10.0, help="spread the frames over at least this long (the 100k default: 10,000 frames/s, within what one simulator process decodes)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = run(args.frames, args.seed, args.min_seconds)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"fuzzed {out['frames']} frames in {out['seconds']:.1f} s: {out['frames_per_target']}")
        print(f"crashes {out['crashes']}; clean streams {', '.join(f'{h:.2f}' for h in out['clean_stream_hz'])} Hz (asked {STREAM_HZ:g}); "
              f"commands answered {out['commands_answered']}/{out['commands_asked']} ({out['command_retries']} resent; "
              f"kernel drops {out['kernel_drops']}); twin mirror advanced "
              f"{out['twin_mirror_advanced_s']:.1f} of {out['vehicle_seconds']:.1f} s")
        print(f"vehicles rejected: {out['rejected']}")
        print(f"twin rejected: {out['twin_rejected']}")
        print(f"twin rate reports advanced {out['twin_reports_advanced_s']:.1f} s; forged chunks dropped: {out['twin_report_drops']}; "
              f"every rate held finite and >= 0: {out['twin_rates_sane']}")
        print("PASS" if out["ok"] else "FAIL")
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
