"""The event writer against TensorBoard's own reader, and CRC32C against its test vector."""

import pytest

from mavtwin.run.tb_events import EventWriter, crc32c


def test_crc32c_check_value():
    assert crc32c(b"123456789") == 0xE3069283  # the standard CRC-32C check value


def test_tensorboard_reads_what_we_write(tmp_path):
    ea_mod = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")
    w = EventWriter(tmp_path)
    for step in range(5):
        w.scalars(step * 10, {"charts/a": step * 1.5, "losses/b": -step})
    w.close()
    ea = ea_mod.EventAccumulator(str(tmp_path))
    ea.Reload()
    assert [(e.step, e.value) for e in ea.Scalars("charts/a")] == [(i * 10, i * 1.5) for i in range(5)]
    assert [e.value for e in ea.Scalars("losses/b")] == [0.0, -1.0, -2.0, -3.0, -4.0]
