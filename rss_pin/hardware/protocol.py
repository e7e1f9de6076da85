r"""The lab's wire formats, byte by byte: force/torque sensors (ATI Net F/T RDT), drives (the
rss_pin drive protocol) and operator input. Every decoder checks the size first and refuses what it
cannot read with :class:`~rss_pin.errors.ProtocolError` (it never parses a datagram of the wrong
size); the encoders refuse a value that does not fit its field.

**RDT** (ATI Net F/T "Raw Data Transfer", UDP, port 49152 by default, big-endian). Request, 8 bytes
``!HHI``: header ``0x1234``, command (``2`` start real-time streaming, ``0`` stop), sample count (``0``:
endless). Response, 36 bytes ``!IIIiiiiii``: rdt_sequence (one per datagram sent), ft_sequence (one
per internal sample), status (``0``: healthy), then Fx, Fy, Fz, Tx, Ty, Tz in counts; a force in N is
``counts / counts_per_force``, a torque in N m ``counts / counts_per_torque``.

**Drives** (one UDP endpoint per platform, little-endian, 52 bytes ``<4sHHIQ7iI``). Command:
magic ``b"RSSD"``, version ``1``, flags (bit 0 enable, bit 1 hold), sequence, time [ns] at which the
targets are due (the sender's monotonic clock), seven targets in encoder counts (aux, then legs
1..6), CRC32 (:func:`zlib.crc32`) of the 48 bytes before it. Feedback: the same layout with magic
``b"RSSF"``, status flags (bit 0 enabled, bit 1 holding, bit 2 fault), the command sequence it
answers, the drive's time [ns], the seven positions the drives hold. An axis' count is
``zero_offset + counts_per_unit * position`` (m or rad; a leg's position is its length).

**Operator input** (UDP, little-endian, 48 bytes ``<6d``): the attitude-control wrench
``[fx, fy, fz, tx, ty, tz]`` at the spacecraft's centre of mass, {L} axes [N, N m].
"""

from __future__ import annotations

import struct
import zlib
from typing import NamedTuple

import numpy as np

from ..errors import ProtocolError

RDT_PORT = 49152
RDT_HEADER = 0x1234
RDT_START, RDT_STOP = 2, 0
RDT_REQUEST = struct.Struct("!HHI")
RDT_RESPONSE = struct.Struct("!IIIiiiiii")

DRIVE = struct.Struct("<4sHHIQ7iI")
DRIVE_VERSION = 1
COMMAND_MAGIC, FEEDBACK_MAGIC = b"RSSD", b"RSSF"
ENABLE, HOLD = 1, 2  # command flags
ENABLED, HOLDING, FAULT = 1, 2, 4  # feedback status
_CRC = DRIVE.size - 4
_BODY, _U32 = struct.Struct("<4sHHIQ7i"), struct.Struct("<I")  # the 48 bytes the CRC covers; the CRC

OPERATOR = struct.Struct("<6d")

INT32 = (-(2**31), 2**31 - 1)
UINT32 = 2**32


class RDTRecord(NamedTuple):
    """One RDT response: sequences, status and the six readings in counts (a named tuple: the
    loop reads one a tick per sensor, and a frozen dataclass costs several times more to make)."""

    rdt_sequence: int
    ft_sequence: int
    status: int
    counts: tuple


class DriveMessage(NamedTuple):
    """One drive datagram: ``flags`` (command flags or feedback status), ``sequence``, ``time_ns``
    and the seven ``positions`` in counts."""

    magic: bytes
    version: int
    flags: int
    sequence: int
    time_ns: int
    positions: tuple


def pack_rdt_request(command: int, count: int = 0) -> bytes:
    """An RDT request datagram.

    Args:
        command: ``RDT_START`` or ``RDT_STOP``.
        count: The samples asked for (0: until stopped).

    Returns:
        The datagram.
    """
    return RDT_REQUEST.pack(RDT_HEADER, command, count)


def unpack_rdt_request(data: bytes) -> tuple[int, int]:
    """Read an RDT request.

    Args:
        data: The datagram.

    Returns:
        ``(command, count)``.

    Raises:
        ProtocolError: The datagram's size, header, CRC, magic or version is wrong (named with the
            value found and the one expected).
    """
    if len(data) != RDT_REQUEST.size:
        raise ProtocolError("RDT request", f"{len(data)} bytes, expected {RDT_REQUEST.size}")
    header, command, count = RDT_REQUEST.unpack(data)
    if header != RDT_HEADER:
        raise ProtocolError("RDT request", f"header 0x{header:04x}, expected 0x{RDT_HEADER:04x}")
    return command, count


def pack_rdt(rdt_sequence: int, ft_sequence: int, status: int, counts) -> bytes:
    """An RDT response datagram.

    Args:
        rdt_sequence: The stream's sequence number (wraps at 2^32).
        ft_sequence: The sensor's own sample number.
        status: The sensor's status word.
        counts: The six readings in counts (int32).

    Returns:
        The datagram.

    Raises:
        ProtocolError: The counts are not six int32.
    """
    c = [int(x) for x in counts]
    if len(c) != 6 or min(c) < INT32[0] or max(c) > INT32[1]:
        raise ProtocolError("RDT response", f"six int32 counts needed, got {c}")
    return RDT_RESPONSE.pack(rdt_sequence % UINT32, ft_sequence % UINT32, status, *c)


def unpack_rdt(data: bytes) -> RDTRecord:
    """Read an RDT response.

    Args:
        data: The datagram.

    Returns:
        The record: sequences, status and counts.

    Raises:
        ProtocolError: The datagram's size, header, CRC, magic or version is wrong (named with the
            value found and the one expected).
    """
    if len(data) != RDT_RESPONSE.size:
        raise ProtocolError("RDT response", f"{len(data)} bytes, expected {RDT_RESPONSE.size}")
    v = RDT_RESPONSE.unpack(data)
    return RDTRecord(v[0], v[1], v[2], v[3:])


def pack_drive(magic: bytes, flags: int, sequence: int, time_ns: int, positions) -> bytes:
    """A drive command (``COMMAND_MAGIC``) or feedback (``FEEDBACK_MAGIC``) datagram, CRC appended.

    Args:
        magic: Which of the two.
        flags: ``ENABLE``, ``HOLD``, ``FAULT``.
        sequence: The command's sequence number (wraps at 2^32).
        time_ns: When the target is due, or when the feedback was read [ns].
        positions: The seven axes in encoder counts (int32).

    Returns:
        The datagram.

    Raises:
        ProtocolError: The positions are not seven int32.
    """
    if isinstance(positions, np.ndarray) and positions.dtype.kind in "iu" and positions.shape == (7,):
        p, ints = positions.tolist(), True  # (the runtime's: int64 counts, Python ints in the list)
    else:
        p = positions.tolist() if isinstance(positions, np.ndarray) else list(positions)
        ints = len(p) == 7 and all(type(x) is int for x in p)
    if not ints and len(p) == 7 and all(isinstance(x, float | int) and float(x).is_integer() for x in p):
        p, ints = [int(x) for x in p], True
    if not ints or min(p) < INT32[0] or max(p) > INT32[1]:
        raise ProtocolError("drive datagram", f"seven int32 positions needed, got {p}")
    body = _BODY.pack(magic, DRIVE_VERSION, flags, sequence % UINT32, int(time_ns), *p)
    return body + _U32.pack(zlib.crc32(body))


def unpack_drive(data: bytes, magic: bytes) -> DriveMessage:
    """Read a drive datagram, checking its size, CRC, magic and version in that order.

    Args:
        data: The datagram.
        magic: The kind expected.

    Returns:
        The message.

    Raises:
        ProtocolError: The datagram's size, header, CRC, magic or version is wrong (named with the
            value found and the one expected).
    """
    what = "drive command" if magic == COMMAND_MAGIC else "drive feedback"
    if len(data) != DRIVE.size:
        raise ProtocolError(what, f"{len(data)} bytes, expected {DRIVE.size}")
    v = DRIVE.unpack(data)
    crc = zlib.crc32(data[:_CRC])
    if v[-1] != crc:
        raise ProtocolError(what, f"CRC32 0x{v[-1]:08x}, computed 0x{crc:08x}")
    if v[0] != magic:
        raise ProtocolError(what, f"magic {v[0]!r}, expected {magic!r}")
    if v[1] != DRIVE_VERSION:
        raise ProtocolError(what, f"version {v[1]}, expected {DRIVE_VERSION}")
    return DriveMessage(v[0], v[1], v[2], v[3], v[4], v[5:12])


def pack_operator(wrench) -> bytes:
    """An operator datagram: a wrench as six float64.

    Args:
        wrench: ``[f; tau]`` (6,).

    Returns:
        The datagram.

    Raises:
        ProtocolError: The wrench is not six numbers.
    """
    w = np.asarray(wrench, float)
    if w.shape != (6,):
        raise ProtocolError("operator input", f"six numbers needed, got shape {w.shape}")
    return OPERATOR.pack(*w)


def unpack_operator(data: bytes) -> np.ndarray:
    """Read an operator datagram (not checked for finiteness: the runtime's watchdog decides what a NaN does).

    Args:
        data: The datagram.

    Returns:
        The wrench (6,).

    Raises:
        ProtocolError: The datagram's size is wrong.
    """
    if len(data) != OPERATOR.size:
        raise ProtocolError("operator input", f"{len(data)} bytes, expected {OPERATOR.size}")
    return np.array(OPERATOR.unpack(data))
