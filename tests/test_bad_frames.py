"""Malformed, truncated, bad-CRC, unknown and foreign frames: counted, dropped, and the
streams go on. MAVLink 1 is no bad frame: it is taken, as ArduPilot takes it (and refused only
under signing, tests/test_signing.py)."""

import math
import random
import socket
import time

from conftest import HOST, command, connect, mavutil, wait_msg

from sim_vehicles.wire.codec import FrameCodec

m = mavutil.mavlink


def _frames():
    enc = FrameCodec(255, 190)
    good = enc.encode(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0))
    bad_crc = good[:-1] + bytes([good[-1] ^ 0xFF])
    # a well-formed MAVLink 2 header with a message id no dialect defines
    unknown = bytes([0xFD, 2, 0, 0, 0, 255, 190, 0xDE, 0xBC, 0x0A, 1, 2, 0, 0])
    foreign = enc.encode(m.MAVLink_command_long_message(99, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    return {
        "garbage": b"\x01\x02hello world\x00" * 3,
        "truncated": good[: len(good) // 2],
        "bad_crc": bad_crc,
        "unknown_msgid": unknown,
        "foreign_target": foreign,
    }


def test_codec_reasons_and_recovery():
    codec = FrameCodec(1, 1)
    frames = _frames()
    for reason in ("garbage", "truncated", "bad_crc", "unknown_msgid"):
        assert codec.decode(frames[reason]) == []
        assert codec.rejects.by_reason[reason] == 1, reason
    v1 = m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(m.MAVLink(None, 255, 190), force_mavlink1=True)
    (hb,) = codec.decode(v1)
    assert hb.get_type() == "HEARTBEAT" and hb.type == 6 and codec.frames_in_v1 == 1 and "mavlink1" not in codec.rejects.by_reason
    # the twin's side keeps a frame of an id its dialect lacks, to count it as received
    keep = FrameCodec(1, 1, keep_unknown=True)
    (unk,) = keep.decode(frames["unknown_msgid"])
    assert unk.get_type() == f"UNKNOWN_{0x0ABCDE}" and keep.rejects.total == 0
    # a good frame behind garbage in the same datagram still decodes
    enc = FrameCodec(255, 190)
    good = enc.encode(m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    (msg,) = codec.decode(b"\x00\x11garbage" + good)
    assert msg.get_type() == "HEARTBEAT"
    # a truncated frame does not swallow the next datagram
    assert codec.decode(good[:5]) == []
    assert [x.get_type() for x in codec.decode(good)] == ["HEARTBEAT"]


def test_bad_frames_counted_and_streams_unharmed(fleet_factory):
    fleet = fleet_factory(1)
    conn = connect(fleet.url(1))
    command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_ATTITUDE, 100_000)
    wait_msg(conn, "ATTITUDE")
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    frames = _frames()
    reps = 50
    t0, n = time.monotonic(), 0
    for i in range(reps):
        for data in frames.values():
            raw.sendto(data, (HOST, fleet.base_port))
        # oversized noise without frame markers, so it counts as garbage and nothing else
        noise = random.Random(i).randbytes(3000).replace(b"\xfd", b"\x00").replace(b"\xfe", b"\x00")
        raw.sendto(noise, (HOST, fleet.base_port))
        if conn.recv_match(type="ATTITUDE", blocking=True, timeout=0.04):
            n += 1
    while time.monotonic() - t0 < 3.0:
        if conn.recv_match(type="ATTITUDE", blocking=True, timeout=0.2):
            n += 1
    rate = n / (time.monotonic() - t0)
    assert 9.0 <= rate <= 11.0, rate
    # a NaN set-point is refused with an ACK, never applied
    conn.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0x0DC7, 0, 0, 0, math.nan, 0, 0, 0, 0, 0, 0, 0)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda a: a.command == m.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED)
    assert ack.result == m.MAV_RESULT_DENIED
    hb = wait_msg(conn, "HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert hb.custom_mode == 0 and not hb.base_mode & 128  # foreign frames changed nothing
    assert fleet.alive()
    summary = fleet.stop()
    v = summary["vehicles"][0]
    for reason in ("truncated", "bad_crc", "unknown_msgid"):
        assert v["rejected"].get(reason) == reps, (reason, v["rejected"])
    assert v["rejected"]["garbage"] >= reps
    assert v["ignored"]["foreign_target"] == reps
    assert summary["handler_errors"] == []


def test_encode_frames_every_message_as_pymavlink_does():
    """The codec's own framing (header, trailing zeros, CRC) is pymavlink's, byte for byte, on
    random messages of every dialect type, STATUSTEXT (a field named ``id``) included."""
    import random

    from sim_vehicles.fuzz import MSG_CLASSES, random_message
    from sim_vehicles.wire.dialect import mavlink as m

    rng = random.Random(7)
    codec, ref = FrameCodec(42, 1), m.MAVLink(None, srcSystem=42, srcComponent=1)
    seen = set()
    for _ in range(6000):
        msg = random_message(rng)
        try:
            want = msg.pack(ref)
        except Exception:
            continue  # a value pymavlink refuses to pack
        assert codec.encode(msg) == want, msg.get_type()
        ref.seq = (ref.seq + 1) % 256
        seen.add(msg.get_msgId())
    # 252 of the 301 types at this seed: the rest hold a value pymavlink itself will not pack
    assert len(seen) > 0.8 * len(MSG_CLASSES) and m.MAVLINK_MSG_ID_STATUSTEXT in seen


def _as_decoded(msg) -> dict:
    """Everything a decoded message holds, NaN made comparable."""
    out = {}
    for k, v in vars(msg).items():
        if k == "_header":
            v = vars(v)
        elif isinstance(v, float) and math.isnan(v):
            v = "nan"
        elif isinstance(v, list):
            v = ["nan" if isinstance(x, float) and math.isnan(x) else x for x in v]
        out[k] = v
    return out


def test_decode_builds_the_object_pymavlink_builds():
    """The codec's fast frame decoder gives pymavlink's own message, attribute for attribute
    (fields, arrays, trimmed strings, header, buffer, payload, CRC), on random messages of
    every dialect type; a frame it cannot vouch for goes to pymavlink's parser."""
    from sim_vehicles.fuzz import MSG_CLASSES, random_message
    from sim_vehicles.wire.dialect import mavlink as m
    from sim_vehicles.wire.frame_decode import decode_frame

    rng = random.Random(11)
    codec, ref = FrameCodec(42, 1), m.MAVLink(None, srcSystem=7, srcComponent=1)
    seen, strings = set(), 0
    for _ in range(6000):
        msg = random_message(rng)
        try:
            frame = codec.encode(msg)
        except Exception:
            continue
        fast = decode_frame(frame)
        assert fast is not None, msg.get_type()
        assert type(fast) is type(ref.decode(bytearray(frame)))
        assert _as_decoded(fast) == _as_decoded(ref.decode(bytearray(frame))), msg.get_type()
        seen.add(msg.get_msgId())
        strings += any(isinstance(v, bytes) for v in vars(fast).values())
    assert len(seen) > 0.8 * len(MSG_CLASSES) and strings > 100
    frames = _frames()
    assert decode_frame(frames["bad_crc"]) is None and decode_frame(frames["unknown_msgid"]) is None
