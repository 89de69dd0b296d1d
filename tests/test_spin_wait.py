"""The lockstep loops' poll-then-sleep wait: it answers at once, sleeps past its poll,
keeps asyncio's timeouts, and refuses bad values by name."""

import asyncio
import socket
import subprocess
import sys
import time

import pytest

from mavtwin.twin.loop_host import LoopHost
from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.wire.errors import BadValue
from sim_vehicles.wire.spin_wait import LOCKSTEP_SPIN_US, SpinSelector, check_spin_us, default_spin_us, new_loop


@pytest.fixture
def pair():
    a, b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    b.bind(("127.0.0.1", 0))
    a.setblocking(False)
    yield a, b
    a.close()
    b.close()


def test_the_selector_returns_what_is_ready_and_keeps_its_timeout(pair):
    a, b = pair
    long_poll, short_poll = SpinSelector(100_000), SpinSelector(20_000)
    for sel in (long_poll, short_poll):
        sel.register(a, 1)  # EVENT_READ
    try:
        # a timeout shorter than the poll ends the poll (half the 100 ms poll: room for a busy host)
        t0 = time.perf_counter()
        assert long_poll.select(0.001) == []
        assert time.perf_counter() - t0 < 0.05
        t0 = time.perf_counter()
        assert short_poll.select(0.06) == []  # past the poll it sleeps out the rest
        assert 0.055 < time.perf_counter() - t0 < 1.0
        b.sendto(b"x", a.getsockname())
        time.sleep(0.01)
        t0 = time.perf_counter()
        ready = long_poll.select(5.0)  # ready now: no poll, no sleep
        assert [key.fileobj for key, _ in ready] == [a] and time.perf_counter() - t0 < 0.05
        a.recv(16)
        assert long_poll.select(0) == []
    finally:
        long_poll.close()
        short_poll.close()


def test_a_datagram_sent_during_the_sleep_still_wakes_it(pair):
    a, b = pair
    loop = new_loop(1000)
    try:
        got = loop.create_future()
        loop.add_reader(a, lambda: got.done() or got.set_result(a.recv(16)))
        loop.call_later(0.05, b.sendto, b"late", a.getsockname())  # past the 1 ms poll
        assert loop.run_until_complete(asyncio.wait_for(got, 5)) == b"late"
        loop.remove_reader(a)
    finally:
        loop.close()


def test_spin_values_are_checked(monkeypatch):
    assert check_spin_us(0) == 0 and check_spin_us(5000) == 5000
    for bad in (-1, 100_001, 1.5, True, "10"):
        with pytest.raises(BadValue, match="spin_us"):
            check_spin_us(bad)
    monkeypatch.delenv("MAVTWIN_SPIN_US", raising=False)
    assert default_spin_us() == LOCKSTEP_SPIN_US
    monkeypatch.setenv("MAVTWIN_SPIN_US", "0")
    assert default_spin_us() == 0
    monkeypatch.setenv("MAVTWIN_SPIN_US", "fast")
    with pytest.raises(BadValue, match="MAVTWIN_SPIN_US='fast'"):
        default_spin_us()
    with pytest.raises(BadValue, match="spin_us"):
        FleetConfig(lockstep=True, spin_us=-5)
    assert FleetConfig(spin_us=500).resolved_spin_us == 0  # free-running fleets sleep
    assert FleetConfig(lockstep=True, spin_us=500).resolved_spin_us == 500


def test_the_simulator_refuses_a_bad_spin_by_name():
    out = subprocess.run([sys.executable, "-m", "sim_vehicles", "--lockstep", "--spin-us", "-3"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "spin_us must be a whole number" in out.stderr


def test_only_a_loop_in_the_callers_thread_polls():
    host = LoopHost(threaded=False, spin_us=700)
    threaded = LoopHost(threaded=True, spin_us=700)
    try:
        assert isinstance(host.loop._selector, SpinSelector)
        assert not isinstance(threaded.loop._selector, SpinSelector)  # free-running: a background thread sleeps
        assert host.call(asyncio.sleep(0, result=3)) == 3
    finally:
        host.stop()
        threaded.stop()


def test_a_wait_over_many_vehicles_resumes_at_the_first_that_had_not_answered():
    from mavtwin.twin.loop_host import every

    got, asked = [False] * 5, []

    def ok(i):
        asked.append(i)
        return got[i]

    cond = every(5, ok)
    assert not cond() and asked == [0]
    got[0] = got[1] = got[3] = True
    assert not cond() and asked == [0, 0, 1, 2]  # 0 and 1 answered: never asked again
    got[2] = got[4] = True
    assert cond() and asked == [0, 0, 1, 2, 2, 3, 4]
    assert cond() and asked[-1] == 4 and len(asked) == 7  # done: nothing left to ask
