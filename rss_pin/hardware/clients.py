"""The runtime's ends of the lab's streams (:mod:`.protocol`), each polled once a tick without
blocking: every datagram waiting is read, checked and counted, and the newest valid one kept.

* :class:`RDTClient`: one force/torque sensor. Sequence gaps (lost datagrams) and datagrams older
  than the newest (reordered or duplicated) are counted; a datagram of the wrong size is refused
  (counted, never parsed); a non-zero status is kept for the watchdog.
* :class:`DriveClient`: one platform's drives. Commands are numbered; feedback that fails its size,
  CRC, magic or version is refused and counted, feedback older than the newest is counted and
  dropped.
* :class:`DatagramInput`: a socket the runtime listens on (operator wrenches, control words).

Every socket is non-blocking; the waits at start-up (:func:`wait_for`) have timeouts.
"""

from __future__ import annotations

import socket
import struct
import time

import numpy as np

from .. import _kernels as _k
from ..errors import LabFault, ProtocolError
from .protocol import (
    COMMAND_MAGIC,
    FEEDBACK_MAGIC,
    RDT_RESPONSE,
    RDT_START,
    RDT_STOP,
    pack_drive,
    pack_rdt_request,
    unpack_drive,
    unpack_rdt,
)

_SEQ = struct.Struct("!I")  # an RDT response's rdt_sequence, read first

def _udp(host: str, port: int, connect: bool) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        if connect:
            sock.connect((host, port))  # only the peer's datagrams arrive
        else:
            sock.bind((host, port))
    except OSError as exc:
        sock.close()
        verb = "reach" if connect else "listen on"
        raise LabFault(f"cannot {verb} {host}:{port}: {exc.strerror or exc}") from None
    sock.setblocking(False)
    return sock


def _drain(sock: socket.socket):
    """Every datagram waiting on ``sock``."""
    while True:
        try:
            yield sock.recv(2048)
        except (BlockingIOError, InterruptedError):
            return
        except ConnectionRefusedError:  # ICMP: nobody at the peer's port (yet)
            continue


class RDTClient:
    """One Net F/T sensor's RDT stream (forces in N, torques in N m via the counts per unit)."""

    def __init__(self, name: str, cfg: dict):
        self.name = name
        self.address = (cfg["host"], cfg["port"])
        self.scale = 1.0 / np.repeat([cfg["counts_per_force"], cfg["counts_per_torque"]], 3)
        self.range = np.asarray(cfg["range"], float)
        self.range_tol = self.range * (1 - 1e-9)
        self._at_range = -1
        self.sock = _udp(cfg["host"], cfg["port"], connect=True)
        # a few seconds of the stream at 1 kHz, should the reader stall (the kernel drops the rest)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.last_seq = None
        self.wrench = None  # newest reading [N, N m]
        self.status = 0
        self.ft_sequence = 0
        self.received = self.lost = self.stale = self.bad_size = 0

    def start(self) -> None:
        """Ask the sensor to start streaming."""
        self.sock.send(pack_rdt_request(RDT_START, 0))

    def stop(self) -> None:
        """Ask the sensor to stop streaming (a peer already gone is no error)."""
        try:
            self.sock.send(pack_rdt_request(RDT_STOP, 0))
        except OSError:
            pass

    def poll(self) -> bool:
        """Read every datagram waiting, counting the lost, stale and misshapen ones.

        Returns:
            Whether a newer sample arrived (then in :attr:`wrench`).
        """
        newest = None
        for data in _drain(self.sock):
            if len(data) != RDT_RESPONSE.size:
                self.bad_size += 1
                continue
            seq = _SEQ.unpack_from(data)[0]
            self.received += 1
            if self.last_seq is not None:
                step = (seq - self.last_seq) % 2**32
                if step == 0 or step > 2**31:  # a duplicate, or older than the newest
                    self.stale += 1
                    continue
                self.lost += step - 1
            self.last_seq = seq
            newest = data
        if newest is None:
            return False
        r = unpack_rdt(newest)  # only the newest is read in full
        self.status, self.ft_sequence = r.status, r.ft_sequence
        w = np.array(r.counts, float)
        w *= self.scale
        self.wrench = w
        self._at_range = _k.first_at_range(w, self.range_tol)
        return True

    def reset_counts(self) -> None:
        """Zero the counts of received, lost, stale and misshapen datagrams."""
        self.received = self.lost = self.stale = self.bad_size = 0

    def at_range(self) -> int:
        """Where the newest reading reaches the sensor's range.

        Returns:
            The index of the first axis at or beyond its range, or -1.
        """
        return self._at_range

    def close(self) -> None:
        """Stop the stream and close the socket."""
        self.stop()
        self.sock.close()


class DriveClient:
    """One platform's drive endpoint."""

    def __init__(self, name: str, cfg: dict):
        self.name = name
        self.address = (cfg["host"], cfg["port"])
        self.sock = _udp(cfg["host"], cfg["port"], connect=True)
        self.sequence = 0
        self.sent: dict[int, int] = {}  # sequence -> when it was sent [ns], the last 64
        self.feedback = None  # newest DriveMessage
        self.counts = None  # ... its positions, an int64 array (converted once, as it arrives)
        self.bad = self.stale = self.received = 0

    def send(self, flags: int, counts, due_ns: int) -> int:
        """Send one command to the drives.

        Args:
            flags: The command's flags (``ENABLE``, ``HOLD``).
            counts: Each axis's target in encoder counts (7,).
            due_ns: When the target is due [ns, the loop's monotonic clock].

        Returns:
            The command's sequence number.
        """
        self.sequence += 1
        data = pack_drive(COMMAND_MAGIC, flags, self.sequence, due_ns, counts)
        try:
            self.sock.send(data)
        except OSError:  # the peer unreachable: the feedback watchdog sees it
            pass
        self.sent[self.sequence] = time.monotonic_ns()
        self.sent.pop(self.sequence - 64, None)
        return self.sequence

    def waiting_ns(self, now_ns: int) -> int:
        """How long the oldest command not yet answered has waited.

        Args:
            now_ns: The time now [ns].

        Returns:
            The wait [ns]: 0 if every command is answered; a command before the last 64 counts from the
            oldest kept.
        """
        answered = self.feedback.sequence if self.feedback is not None else 0
        behind = (self.sequence - answered) % 2**32  # the commands sent since (the wire's sequence wraps)
        if behind == 0 or behind > 2**31:
            return 0
        oldest = self.sent.get(self.sequence - min(behind, 64) + 1)
        return max(0, now_ns - oldest) if oldest is not None else 0

    def poll(self) -> bool:
        """Read every datagram waiting, counting the malformed and stale ones.

        Returns:
            Whether newer feedback arrived (then in :attr:`feedback` and :attr:`counts`).
        """
        new = False
        for data in _drain(self.sock):
            try:
                msg = unpack_drive(data, FEEDBACK_MAGIC)
            except ProtocolError:
                self.bad += 1
                continue
            self.received += 1
            if self.feedback is not None:
                step = (msg.sequence - self.feedback.sequence) % 2**32
                if step == 0 or step > 2**31:  # a duplicate, or answers an older command
                    self.stale += 1
                    continue
            self.feedback = msg
            new = True
        if new:
            self.counts = np.array(self.feedback.positions, np.int64)
        return new

    def reset_counts(self) -> None:
        """Zero the counts of received, malformed and stale datagrams."""
        self.bad = self.stale = self.received = 0

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


class DatagramInput:
    """A socket the runtime listens on; :meth:`poll` returns the datagrams waiting."""

    def __init__(self, host: str, port: int):
        self.sock = _udp(host, port, connect=False)

    def poll(self) -> list[bytes]:
        """Read what is waiting.

        Returns:
            The datagrams, oldest first.
        """
        return list(_drain(self.sock))

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


def wait_for(what: str, ready, timeout: float, poke=None, every: float = 0.02) -> None:
    """Wait until something is ready, poking it meanwhile.

    Args:
        what: What is waited for, for the error.
        ready: Called after each wait; true ends it.
        timeout: How long to wait [s].
        poke: Called before each wait (e.g. to send a request again).
        every: The wait between tries [s].

    Raises:
        LabFault: ``ready()`` was not true within ``timeout`` (``what`` named).
    """
    t_end = time.monotonic() + timeout
    while True:
        if poke is not None:
            poke()
        time.sleep(every)
        if ready():
            return
        if time.monotonic() > t_end:
            raise LabFault(f"{what} did not answer within {timeout:g} s")
