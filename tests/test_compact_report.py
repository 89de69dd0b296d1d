"""The compact rate report (``sim_vehicles/wire/compact_report.py``): its error bound, its size
on the wire against the float report's, and the frames it refuses; decoded as MAVLink 2 frames
by pymavlink, as any station would."""

from __future__ import annotations

import numpy as np
import pytest

from sim_vehicles.wire import compact_report as cr
from sim_vehicles.wire import rate_report
from sim_vehicles.wire.dialect import mavlink as m


def _wire(msgs) -> list[bytes]:
    mav = m.MAVLink(None, srcSystem=1, srcComponent=rate_report.RATE_COMPID)
    return [bytes(msg.pack(mav)) for msg in msgs]


def _through_the_wire(msgs):
    """Each frame packed and parsed again (MAVLink 2 trims a payload's zero tail, the parser pads it)."""
    rx = m.MAVLink(None)
    return [rx.parse_char(bytearray(raw)) for raw in _wire(msgs)]


@pytest.mark.parametrize("bits", [4, 8])
def test_a_report_comes_back_within_its_bound_and_the_bound_is_what_the_docs_say(bits):
    rng = np.random.default_rng(3)
    rates = rng.uniform(0.5, 26.0, 100)
    frames = _through_the_wire(cr.encode(12_345, rates, bits))
    assert len(frames) == 1 and cr.is_compact(frames[0]) and rate_report.is_report(frames[0])
    t_ms, n, first, vals = cr.decode(frames[0])
    assert (t_ms, n, first) == (12_345, 100, 0)
    err = np.abs(np.array(vals) - rates)
    bound = cr.error_bound(rates, bits)
    documented = (rates.max() - rates.min()) / (2 * ((1 << bits) - 1))
    assert err.max() <= bound + 1e-12 and bound <= documented * (1 + 2 ** -10) + 1e-3
    assert err.max() > 0.5 * bound  # the bound is tight, not a loose promise


def test_at_4_bits_a_100_user_report_is_one_81_byte_frame_where_the_float_one_is_482():
    rates = np.linspace(1.0, 25.0, 100)
    compact = sum(map(len, _wire(cr.encode(1000, rates, 4))))
    floats = sum(map(len, _wire(rate_report.encode(1_000_000, rates))))
    assert compact <= 81 and floats >= 480
    assert floats / compact > 5.9


def test_many_users_travel_in_chunks_and_are_assembled_whole():
    rates = np.linspace(0.0, 30.0, 500)
    frames = _through_the_wire(cr.encode(2000, rates, 4))
    assert len(frames) == -(-500 // cr.per_chunk(4)) == 3
    asm = rate_report.ReportAssembler(500)
    for f in reversed(frames):
        assert asm.add(f) is None
    assert asm.time_ms == 2000 and np.abs(asm.rates - rates).max() <= max(cr.error_bound(rates[i:i + 230], 4) for i in (0, 230, 460))


def test_equal_rates_have_no_step_and_come_back_exactly():
    frames = _through_the_wire(cr.encode(5, np.full(7, 3.0), 4))
    assert cr.decode(frames[0])[3] == [3.0] * 7


def _frame(**edit):
    msg = cr.encode(1000, np.linspace(1.0, 9.0, 10), 4)[0]
    raw = bytearray(msg.payload[:msg.payload_length])
    for offset, value in edit.pop("bytes", {}).items():
        raw[offset:offset + len(value)] = value
    length = edit.pop("length", len(raw))
    return m.MAVLink_tunnel_message(0, 0, cr.PAYLOAD_TYPE, length, list(raw) + [0] * (128 - len(raw)))


@pytest.mark.parametrize("edit, why", [
    (dict(bytes={12: b"\x05"}), "bits per rate"),
    (dict(bytes={10: np.float16(np.nan).tobytes()}), "scale not finite"),
    (dict(bytes={8: np.float16(-1.0).tobytes()}), "scale not finite or negative"),
    (dict(bytes={6: (3).to_bytes(2, "little")}), "chunk grid"),
    (dict(length=12), "header"),
    (dict(length=20), "take 18 B"),
])
def test_a_malformed_compact_chunk_is_dropped_counted_and_named(edit, why):
    asm = rate_report.ReportAssembler(10)
    said = asm.add(_frame(**edit))
    assert said is not None and said.startswith("compact chunk malformed") and why in said
    assert asm.dropped == 1 and asm.rates is None
    assert asm.add(_frame()) is None and asm.rates is not None  # the next good one stands


def test_a_compact_report_for_another_user_count_is_refused():
    asm = rate_report.ReportAssembler(11)
    assert "wrong user count" in asm.add(_frame())


@pytest.mark.parametrize("rates", [[1.0, float("nan")], [-0.1, 2.0], [1e6]])
def test_the_encoder_refuses_rates_it_cannot_carry(rates):
    with pytest.raises(ValueError, match="finite rates in"):
        cr.encode(0, rates)
