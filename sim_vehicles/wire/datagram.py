"""The asyncio datagram adapter both sides use: each datagram goes to a callback."""

from __future__ import annotations

import asyncio
from typing import Callable


class CallbackDatagrams(asyncio.DatagramProtocol):
    """Hands each datagram to ``on_datagram(data, addr)``; keeps the transport."""

    def __init__(self, on_datagram: Callable[[bytes, object], None]) -> None:
        self.on_datagram = on_datagram
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport) -> None:
        self.transport = transport

    def datagram_received(self, data: bytes, addr) -> None:
        self.on_datagram(data, addr)

    def error_received(self, exc) -> None:
        pass  # ICMP port-unreachable from a peer that went away or restarts: silence shows elsewhere
