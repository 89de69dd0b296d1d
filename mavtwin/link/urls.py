"""Connection URLs as pymavlink spells them: udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT."""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ("udpout", "udpin", "tcp")


@dataclass(frozen=True)
class Url:
    kind: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse(url: str) -> Url:
    kind, sep, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if not sep or kind not in KINDS or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"bad vehicle URL {url!r}: want one of {', '.join(k + ':HOST:PORT' for k in KINDS)}")
    return Url(kind, host, int(port))
