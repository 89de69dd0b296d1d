"""Where the fleet's asyncio loop runs, and waits that the input path resolves.

Free-running, the loop runs in a background thread, so heartbeats go on between calls. In
lockstep vehicle time moves only inside calls, so the loop runs in the caller's thread: a
thread hop costs ~200 us here, a fifth of a slot. (A caller that already runs an event loop,
a notebook say, gets the thread.)
"""

from __future__ import annotations

import asyncio
import threading
from typing import Callable

from sim_vehicles.wire.spin_wait import new_loop


def _loop_running_here() -> bool:
    try:
        asyncio.get_running_loop()
        return True
    except RuntimeError:
        return False


def every(n: int, ok: Callable[[int], bool]) -> Callable[[], bool]:
    """A condition for ``LoopHost.until``: ``ok(i)`` holds for each of n items. ``ok`` must stay
    true once true within the wait (a sample came, an ACK came), so each check resumes at the
    first item that did not hold: the input path pokes once a datagram, and checking all n at
    each poke cost n^2 a slot (65,536 checks at 256 vehicles)."""
    first = 0

    def cond() -> bool:
        nonlocal first
        while first < n and ok(first):
            first += 1
        return first == n

    return cond


class LoopHost:
    def __init__(self, threaded: bool, spin_us: int = 0) -> None:
        threaded = threaded or _loop_running_here()
        self.loop = asyncio.new_event_loop() if threaded else new_loop(spin_us)
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self.loop.run_forever, name="mavtwin-link", daemon=True)
            self._thread.start()
        self._waiters: list[tuple] = []

    def call(self, coro, timeout: float | None = None):
        """Run ``coro`` on the loop and return its result."""
        if self._thread is None:
            return self.loop.run_until_complete(coro)  # every wait inside has its own timeout
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    @property
    def alive(self) -> bool:
        return self._thread is None or self._thread.is_alive()

    def poke(self) -> None:
        """New input arrived: resolve every waiter whose condition now holds."""
        if not self._waiters:
            return
        keep = []
        for cond, fut in self._waiters:
            if fut.done():
                continue
            if cond():
                fut.set_result(True)
            else:
                keep.append((cond, fut))
        self._waiters = keep

    async def until(self, cond, timeout_s: float) -> bool:
        """True once ``cond()`` holds (checked on every poke), False after ``timeout_s``.
        A future resolved by the input path: asyncio.wait_for per wait costs too much here."""
        if cond():
            return True
        fut = self.loop.create_future()
        self._waiters.append((cond, fut))
        timer = self.loop.call_later(timeout_s, lambda: fut.done() or fut.set_result(False))
        try:
            return await fut
        finally:
            timer.cancel()

    def stop(self) -> None:
        if self._thread is not None:
            self.loop.call_soon_threadsafe(self.loop.stop)
            self._thread.join(timeout=5)
        else:
            self.loop.run_until_complete(asyncio.sleep(0))  # let closed transports finish
            self.loop.close()
