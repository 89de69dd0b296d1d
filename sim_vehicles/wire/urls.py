"""Connection URLs, one grammar for both sides: ``udpout:HOST:PORT`` (send there),
``udpin:HOST:PORT`` (bind there and answer who streams to us), ``tcp:HOST:PORT`` (connect).

pymavlink reads a bare ``udp:`` as ``udpin:``, while SITL's ``--out udp:`` sends: the two
disagree, so ``udp:`` is refused with a hint instead of guessed. MAVSDK's own spelling,
``udpin://HOST:PORT`` and ``udpout://HOST:PORT``, means the same as without the slashes.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import BadValue

KINDS = ("udpout", "udpin", "tcp")


@dataclass(frozen=True)
class Url:
    kind: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse(url: str, kinds: tuple[str, ...] = KINDS, what: str = "vehicle URL") -> Url:
    """``what`` names the URL in the error ("--out", "--serve", "clock URL", ...)."""
    want = ", ".join(k + ":HOST:PORT" for k in kinds)
    kind, sep, rest = url.partition(":")
    if rest.startswith("//"):  # MAVSDK's form (udpin://HOST:PORT)
        rest = rest[2:]
    if kind == "udp" and sep:
        raise BadValue(f"bad {what} {url!r}: 'udp:' is ambiguous (pymavlink binds, SITL's --out sends); write {want}")
    host, _, port = rest.rpartition(":")
    if not sep or kind not in kinds or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise BadValue(f"bad {what} {url!r}: want {want}")
    return Url(kind, host, int(port))


__all__ = ["KINDS", "Url", "parse"]
