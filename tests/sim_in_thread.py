"""Test helpers: a sim_vehicles Fleet in a background thread (so a test can read the
simulator's own state), and a UDP relay that counts the bytes passing each way."""

from __future__ import annotations

import asyncio
import selectors
import socket
import threading

from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.server import Fleet


class ThreadFleet:
    def __init__(self, cfg: FleetConfig) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.fleet = Fleet.__new__(Fleet)

        async def start():
            self.fleet.__init__(cfg)
            await self.fleet.__aenter__()
            self.task = asyncio.get_running_loop().create_task(self.fleet.run())

        asyncio.run_coroutine_threadsafe(start(), self.loop).result(10)

    def vehicle(self, k: int):
        return self.fleet.slots[k - 1].vehicle

    def close(self) -> None:
        async def stop():
            self.fleet.close()
            await self.task

        asyncio.run_coroutine_threadsafe(stop(), self.loop).result(10)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5)


class CountingRelay:
    """Twin <-> relay port <-> vehicle port, counting every byte of every datagram."""

    def __init__(self, vehicle_addr: tuple[str, int]) -> None:
        self.vehicle_addr = vehicle_addr
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.to_vehicle = 0
        self.to_twin = 0
        self._twin = None
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self.front, selectors.EVENT_READ)
        sel.register(self.back, selectors.EVENT_READ)
        while not self._stop:
            for key, _ in sel.select(0.05):
                data, addr = key.fileobj.recvfrom(65536)
                if key.fileobj is self.front:
                    self._twin = addr
                    self.to_vehicle += len(data)
                    self.back.sendto(data, self.vehicle_addr)
                elif self._twin is not None:
                    self.to_twin += len(data)
                    self.front.sendto(data, self._twin)
        sel.close()

    def close(self) -> None:
        self._stop = True
        self.thread.join(2)
        self.front.close()
        self.back.close()
