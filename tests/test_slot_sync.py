"""The slot protocol, sans-IO: a session and a vehicle wired together in memory, exact control
over which sample arrives."""

from mavtwin.link.session import SessionConfig, VehicleSession
from mavtwin.twin.slot_sync import SlotSync
from sim_vehicles.vehicle import Vehicle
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
    assert sync.staleness([0]) == {"slots": 2, "stale_slots": [1], "max_stale_ms": [1000], "lost_frames": [0]}

    sync.begin_lockstep(start_ms + 3000)
    w.to(w.t + 1_000_000)
    assert sync.done(mirrors, [False])
    sync.finish(mirrors)
    assert sync.stale_slots == [1] and sync.slots == 3


def test_free_running_slot_ends_tau_after_the_last_sample():
    w = Wire()
    w.to(15_000_000)
    sync = SlotSync(1, 1000)
    mirrors = [w.s.mirror]
    last = w.s.mirror.position_ms
    sync.begin_free(mirrors)
    assert sync.ends == [last + 1000] and not sync.done(mirrors, [False])
    w.to(w.t + 1_100_000)
    assert sync.done(mirrors, [False]) and w.s.mirror.position_ms >= last + 1000
