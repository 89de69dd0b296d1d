"""PX4 sends messages of ids the twin's dialect (pymavlink's ardupilotmega) lacks: EVENT,
CURRENT_EVENT_SEQUENCE, LINK_NODE_STATUS and more. On a real PX4 SITL log they are received,
CRC-checked and named, and the sequence numbers they use are no loss (it was 77 lost frames)."""

from pathlib import Path

from mavtwin.link.session import VehicleSession
from sim_vehicles.wire.tlog_read import read
from sim_vehicles.wire.upstream_ids import UPSTREAM, name_of

PX4_LOG = Path(__file__).parent / "fixtures" / "px4-sitl-sih-fly.tlog"


def _feed(keep_unknown: bool) -> VehicleSession:
    s = VehicleSession()
    s.codec.keep_unknown = keep_unknown
    log = read(PX4_LOG)
    assert not log.skipped  # every frame of it checks out, upstream ids with their CRC_EXTRA included
    for fr in log.frames:
        if fr.src[0] == 1:  # what the vehicle sent, as the twin heard it
            s.receive_datagram(fr.raw, fr.t_us / 1e6)
    return s


def test_px4_frames_of_ids_the_dialect_lacks_are_received_not_lost():
    s = _feed(keep_unknown=True)
    assert s.mirror.autopilot == 12 and s.traffic.lost == 0
    unknown = s.traffic.unknown_ids
    assert unknown["EVENT"] >= 40 and unknown["CURRENT_EVENT_SEQUENCE"] >= 20 and unknown["LINK_NODE_STATUS"] >= 1
    # every one decoded; the few before the vehicle's first heartbeat count as strangers', as any frame then
    assert s.codec.unknown_in - s.traffic.unknown_system <= sum(unknown.values()) <= s.codec.unknown_in and not s.codec.rejects.total
    assert s.traffic.as_dict()["unknown_ids"] == dict(unknown)
    # counted in the traffic by name, bytes and all
    assert s.traffic.by_type_in["EVENT"] == unknown["EVENT"] and s.traffic.bytes_by_type_in["EVENT"] > 0


def test_dropping_them_would_count_their_sequence_numbers_as_loss():
    s = _feed(keep_unknown=False)  # what the twin did before: the frames rejected as unknown ids
    assert s.codec.rejects.by_reason["unknown_msgid"] > 50
    assert s.traffic.lost >= s.codec.rejects.by_reason["unknown_msgid"] - 5  # each one a "gap"


def test_the_table_names_ids_and_falls_back():
    assert name_of(410) == "EVENT" and name_of(8) == "LINK_NODE_STATUS" and name_of(999_999) == "UNKNOWN_999999"
    assert all(0 <= crc <= 255 for _, crc in UPSTREAM.values())
