"""The twin's traffic counters: loss from sequence gaps, and a frame that comes after a later
one (UDP reorders, as PX4 SITL's did on loopback) is late, not lost."""

from mavtwin.link.traffic import Traffic
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m


def frames(seqs):
    """Heartbeats of system 1 with these sequence numbers, as the twin decodes them."""
    out, rx = [], FrameCodec(255, 190)
    for seq in seqs:
        mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
        mav.seq = seq
        (msg,) = rx.decode(m.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3).pack(mav))
        out.append(msg)
    return out


def count(seqs) -> Traffic:
    t = Traffic()
    for msg in frames(seqs):
        t.message_in(msg)
    return t


def test_gaps_are_loss():
    t = count([10, 11, 14, 15])
    assert t.lost == 2 and t.reordered == 0 and t.msgs_in == 4


def test_a_swapped_pair_is_no_loss():
    t = count([10, 12, 11, 13])  # as PX4 SITL's frames once came, on loopback
    assert t.lost == 0 and t.reordered == 1 and t.as_dict()["reordered"] == 1


def test_a_repeat_is_neither_loss_nor_a_late_frame():
    t = count([10, 11, 11, 12])
    assert t.lost == 0 and t.reordered == 0


def test_late_frames_fill_only_their_own_gaps_across_the_wrap():
    t = count([250, 253, 251, 254, 2, 255, 1])  # 251 and 255 late, 252 and 0 lost
    assert t.lost == 2 and t.reordered == 3  # (1 fills the gap 254 -> 2 opened too)
