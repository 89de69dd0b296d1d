"""The thin asyncio adapter: one transport per session, flushed after every input and timer.

``udpout`` sends to the vehicle; ``udpin`` binds and answers whoever sent last (a vehicle
streaming to us, SITL's ``--out``); ``tcp`` connects (SITL's TCP port) and parses a stream.
"""

from __future__ import annotations

import asyncio
from typing import Callable

from mavtwin.link.session import VehicleSession
from sim_vehicles.wire.codec import coalesce
from sim_vehicles.wire.datagram import CallbackDatagrams
from sim_vehicles.wire.urls import parse


class Link:
    def __init__(self, session: VehicleSession, now: Callable[[], float], on_input: Callable[[], None]) -> None:
        self.session = session
        self.now = now
        self.on_input = on_input
        self._send: Callable[[bytes], None] | None = None
        self._remote = None
        self._stream = False
        self._closers: list[Callable[[], None]] = []

    def on_data(self, data: bytes, addr=None) -> None:
        got = self.session.receive_datagram(data, self.now(), stream=self._stream)
        if got and addr is not None and self._remote is None:
            self._remote = addr  # udpin: answer the vehicle streaming to us, not whoever spoke first
        self.flush()
        self.on_input()

    def flush(self) -> None:
        if self._send is None:
            return
        for buf in coalesce(self.session.datagrams_to_send(self.now())):
            self._send(buf)

    def close(self) -> None:
        for c in self._closers:
            c()
        self._closers.clear()
        self._send = None


async def open_link(url: str, session: VehicleSession, now: Callable[[], float], on_input: Callable[[], None] = lambda: None) -> Link:
    u = parse(url)
    loop = asyncio.get_running_loop()
    link = Link(session, now, on_input)
    if u.kind == "tcp":
        reader, writer = await asyncio.open_connection(u.host, u.port)
        link._stream = True

        async def pump():
            while data := await reader.read(65536):
                link.on_data(data)

        task = loop.create_task(pump())
        link._send = writer.write
        link._closers += [task.cancel, writer.close]
        return link
    if u.kind == "udpout":
        transport, _ = await loop.create_datagram_endpoint(lambda: CallbackDatagrams(link.on_data), remote_addr=(u.host, u.port))
        link._send = transport.sendto
    else:
        transport, _ = await loop.create_datagram_endpoint(lambda: CallbackDatagrams(link.on_data), local_addr=(u.host, u.port))

        def send(buf: bytes) -> None:
            if link._remote is not None:
                transport.sendto(buf, link._remote)

        link._send = send
    link._closers.append(transport.close)
    return link
