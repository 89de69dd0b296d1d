"""The slot protocol, sans-IO: a session and a vehicle wired together in memory, exact control
over which sample arrives."""

from conftest import quick_vehicle as Vehicle

from mavtwin.link.session import SessionConfig, VehicleSession
from mavtwin.twin.slot_sync import SlotSync
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m

POS = m.MAVLINK_MSG_ID_LOCAL_POSITION_NED
CFG = SessionConfig(streams_hz=((POS, 1.0), (m.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0)))


class Wire:
    """Both cores in memory: ``to(t_us)`` runs them to vehicle time t, dropping what ``drop`` says."""

    def __init__(self) -> None:
        self.s, self.v = VehicleSession(CFG), Vehicle(1)
        self.codec = FrameCodec(1, 1)
        self.t = 0

    def to(self, t_us: int, step_us: int = 50_000, drop=lambda msg: False) -> None:
        while self.t < t_us:
            self.t = min(self.t + step_us, t_us)
            for buf in self.s.datagrams_to_send(self.t / 1e6):
                for msg in self.codec.decode(buf):
                    self.v.receive(msg, self.t)
            for msg in self.v.tick(self.t):
                if not drop(msg):
                    self.s.receive_datagram(self.codec.encode(msg), self.t / 1e6)


def test_lockstep_slots_end_on_the_sample_stamped_at_their_end_and_count_the_stale_ones():
    w = Wire()
    w.to(15_000_000)
    assert w.s.ready
    # restart the position stream now, as the twin aligns streams before an episode
    w.s.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, POS, 1e6)
    w.to(w.t + 1)
    start_ms = w.t // 1000
    sync = SlotSync(1, 1000)
    mirrors = [w.s.mirror]

    sync.begin_lockstep(start_ms + 1000)
    w.to(w.t + 999_000)
    assert not sync.done(mirrors, [False])  # the ACK-free part: no sample yet, not done
    w.to(w.t + 1000)
    assert sync.done(mirrors, [False]) and w.s.mirror.position_ms == start_ms + 1000
    sync.finish(mirrors)

    sync.begin_lockstep(start_ms + 2000)
    w.to(w.t + 1_000_000, drop=lambda msg: msg.get_msgId() == POS)  # that slot's sample is lost
    assert not sync.done(mirrors, [False])
    assert sync.done(mirrors, [True])  # a lost vehicle ends the wait (the driver raises)
    sync.finish(mirrors)
    assert sync.staleness([0]) == {"slots": 2, "stale_slots": [1], "max_stale_ms": [1000], "late_slots": [0], "lost_frames": [0]}

    sync.begin_lockstep(start_ms + 3000)
    w.to(w.t + 1_000_000)
    assert sync.done(mirrors, [False])
    sync.finish(mirrors)
    assert sync.stale_slots == [1] and sync.slots == 3


def test_free_running_slots_lie_on_a_tau_grid_of_the_vehicle_clock():
    w = Wire()
    w.to(15_000_000)
    sync = SlotSync(1, 1000)
    mirrors = [w.s.mirror]
    a = w.s.mirror.position_ms  # the newest sample: the grid's anchor

    def at(ms):  # run both to the anchor + ms of vehicle time
        w.to((a + ms) * 1000)

    sync.begin_free(mirrors)
    assert sync.ends == [a + 1000] and not sync.done(mirrors, [False])
    at(1000)
    assert sync.done(mirrors, [False]) and w.s.mirror.position_ms == a + 1000
    sync.finish(mirrors)
    # the twin spent 300 ms of vehicle time between slots: the grid does not move with it
    at(1300)
    sync.begin_free(mirrors)
    assert sync.ends == [a + 2000] and not sync.done(mirrors, [False])
    at(2000)
    assert sync.done(mirrors, [False])
    sync.finish(mirrors)
    # a sample a little early (jitter) still closes its slot: the first within tau/2 of the end
    sync.begin_free(mirrors)
    at(2990)
    mirrors[0].position_ms = a + 2990
    assert sync.done(mirrors, [False])
    sync.finish(mirrors)
    assert sync.stale_slots == [0] and sync.late_slots == [0]
    # the twin took longer than tau/2: the next end (a + 4000) is already sampled, so late
    at(4600)
    sync.begin_free(mirrors)
    assert sync.late_slots == [1] and sync.ends == [a + 5000]
    sync.realign()  # after homing: anchor afresh
    at(5200)
    sync.begin_free(mirrors)
    assert sync.ends == [a + 6000] and sync.late_slots == [1]
    # a fresh grid whose first slot begins most of a sample after the newest one (PX4's OFFBOARD,
    # confirmed by a later heartbeat): it starts where the vehicle's clock is, so the slot is not cut short
    sync.realign()
    sync.begin_free(mirrors, [a + 6900])
    assert sync.ends == [a + 7900]
    at(7000)
    assert not sync.done(mirrors, [False])  # the sample at a + 7000 is 100 ms into the slot: not its end
    at(8000)
    assert sync.done(mirrors, [False]) and mirrors[0].position_ms == a + 8000  # within tau/2 of the end: it closes it
