"""MAVLink 2 message signing: keys, and the check on every incoming signed frame (pure).

A signature is the first 6 bytes of SHA-256(key + frame up to its CRC + link id + 48-bit
timestamp), the timestamp in 10 µs units since 2015-01-01. A frame is accepted when it is
signed, the signature matches, and its timestamp is newer than the last one accepted on its
stream (link id, system, component); a stream's first frame may be at most a minute older
than the newest timestamp this end knows. Unlike pymavlink's own check, a bad signature
never moves a stream's timestamp on, so forged frames cannot block real ones.

Key files hold 64 hex digits, are created 0600 and refused when others may read them.
"""

from __future__ import annotations

import hashlib
import os
import secrets
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .errors import BadValue

SIGN_EPOCH_US = 1_420_070_400_000_000  # 2015-01-01T00:00Z
NEW_STREAM_WINDOW = 6_000_000  # one minute in 10 µs units


def timestamp(unix_us: int) -> int:
    """MAVLink signing time of a Unix time in µs."""
    return max(0, (unix_us - SIGN_EPOCH_US) // 10)


def write_key(path: str | Path) -> Path:
    """A new random 32-byte key in a new 0600 file (never overwrites one)."""
    p = Path(path)
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(32) + "\n")
    return p


def read_key(path: str | Path) -> bytes:
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise BadValue(f"signing key {p}: no such file (create one with 'mavtwin keygen {p}')") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise BadValue(f"signing key {p} is open to other users (mode {stat.S_IMODE(mode):04o}): chmod 600 {p}")
    text = p.read_text().strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != 32:
        raise BadValue(f"signing key {p}: want 64 hex digits (32 bytes), as 'mavtwin keygen' writes")
    return key


@dataclass
class Signing:
    """One end's signing state: its key, link id, clock, and the streams it has accepted."""

    key: bytes
    clock_us: Callable[[], int]
    """Unix time in µs at this end (vehicle time for the simulator)."""
    link_id: int = 0
    newest: int = 0
    streams: dict = field(default_factory=dict)

    def now(self) -> int:
        return max(timestamp(self.clock_us()), self.newest)

    def check(self, buf: bytes | bytearray, src: tuple[int, int]) -> str | None:
        """None if the frame is acceptable, else why not: unsigned, bad_signature, replayed."""
        if len(buf) < 10 or buf[0] != 0xFD or not buf[2] & 0x01:
            return "unsigned"
        if hashlib.sha256(self.key + bytes(buf[:-6])).digest()[:6] != bytes(buf[-6:]):
            return "bad_signature"
        ts = int.from_bytes(buf[-12:-6], "little")
        stream = (buf[-13], *src)
        last = self.streams.get(stream)
        if (last is not None and ts <= last) or (last is None and ts + NEW_STREAM_WINDOW < self.now()):
            return "replayed"
        self.streams[stream] = ts
        self.newest = max(self.newest, ts)
        return None
