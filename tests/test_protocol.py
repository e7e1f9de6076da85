"""The wire formats: byte layouts against struct by hand, round trips, and every refusal."""

import struct
import zlib

import numpy as np
import pytest

from rss_pin.errors import ProtocolError
from rss_pin.hardware import protocol as p


def test_rdt_request_bytes():
    assert p.pack_rdt_request(p.RDT_START, 0) == bytes.fromhex("1234" "0002" "00000000")
    assert p.unpack_rdt_request(bytes.fromhex("1234000000000005")) == (p.RDT_STOP, 5)
    with pytest.raises(ProtocolError, match="7 bytes, expected 8"):
        p.unpack_rdt_request(b"\x12\x34\x00\x02\x00\x00\x00")
    with pytest.raises(ProtocolError, match="header 0x4321"):
        p.unpack_rdt_request(bytes.fromhex("4321000200000000"))


def test_rdt_response_round_trip_and_layout():
    counts = (1, -2, 2**31 - 1, -(2**31), 0, 123456)
    data = p.pack_rdt(7, 9, 0x80000000, counts)
    assert len(data) == 36
    assert data[:12] == bytes.fromhex("00000007" "00000009" "80000000")  # big-endian
    assert data[12:16] == (1).to_bytes(4, "big", signed=True)
    r = p.unpack_rdt(data)
    assert (r.rdt_sequence, r.ft_sequence, r.status, r.counts) == (7, 9, 0x80000000, counts)
    assert p.unpack_rdt(p.pack_rdt(2**32 + 3, 0, 0, [0] * 6)).rdt_sequence == 3  # wraps
    for bad in (data[:-1], data + b"\0"):
        with pytest.raises(ProtocolError, match=f"{len(bad)} bytes, expected 36"):
            p.unpack_rdt(bad)
    with pytest.raises(ProtocolError, match="int32"):
        p.pack_rdt(0, 0, 0, [2**31] + [0] * 5)


def test_drive_layout_crc_and_round_trip():
    pos = np.array([0, -5, 2**31 - 1, -(2**31), 17, 18, 19], dtype=np.int64)
    data = p.pack_drive(p.COMMAND_MAGIC, p.ENABLE | p.HOLD, 42, 10**18, pos)
    assert len(data) == 52
    by_hand = struct.pack("<4sHHIQ7i", b"RSSD", 1, 3, 42, 10**18, *pos.tolist())
    assert data[:48] == by_hand
    assert data[48:] == struct.pack("<I", zlib.crc32(by_hand))
    m = p.unpack_drive(data, p.COMMAND_MAGIC)
    assert (m.flags, m.sequence, m.time_ns, m.positions) == (3, 42, 10**18, tuple(pos.tolist()))


@pytest.mark.parametrize("mangle, problem", [
    (lambda d: d[:-1], "51 bytes, expected 52"),
    (lambda d: d + b"\0", "53 bytes, expected 52"),
    (lambda d: d[:20] + bytes([d[20] ^ 1]) + d[21:], "CRC32"),
    (lambda d: d[:-1] + bytes([d[-1] ^ 0xFF]), "CRC32"),
])
def test_drive_refusals(mangle, problem):
    data = p.pack_drive(p.FEEDBACK_MAGIC, p.ENABLED, 1, 5, [0] * 7)
    with pytest.raises(ProtocolError, match=problem):
        p.unpack_drive(mangle(data), p.FEEDBACK_MAGIC)


def test_drive_magic_and_version_checked_after_the_crc():
    cmd = p.pack_drive(p.COMMAND_MAGIC, 0, 1, 5, [0] * 7)
    with pytest.raises(ProtocolError, match="magic b'RSSD', expected b'RSSF'"):
        p.unpack_drive(cmd, p.FEEDBACK_MAGIC)
    body = struct.pack("<4sHHIQ7i", b"RSSF", 2, 0, 1, 5, *[0] * 7)
    with pytest.raises(ProtocolError, match="version 2, expected 1"):
        p.unpack_drive(body + struct.pack("<I", zlib.crc32(body)), p.FEEDBACK_MAGIC)


@pytest.mark.parametrize("positions", [[0] * 6, [0] * 6 + [2**31], [0] * 6 + [float("nan")], [0] * 6 + [0.5]])
def test_drive_positions_that_do_not_fit(positions):
    with pytest.raises(ProtocolError, match="seven int32 positions"):
        p.pack_drive(p.COMMAND_MAGIC, 0, 1, 5, positions)


def test_operator_round_trip():
    w = [1.5, -2.0, 3.0, 0.1, -0.2, 1e-3]
    data = p.pack_operator(w)
    assert data == struct.pack("<6d", *w)
    assert p.unpack_operator(data).tolist() == w
    assert np.isnan(p.unpack_operator(p.pack_operator([float("nan")] + [0.0] * 5))[0])  # the watchdog decides
    with pytest.raises(ProtocolError, match="47 bytes, expected 48"):
        p.unpack_operator(data[:-1])
