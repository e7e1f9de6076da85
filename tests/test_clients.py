"""The runtime's stream clients against hand-made datagrams on 127.0.0.1: gaps, duplicates,
reordering, wrong sizes and bad CRCs counted, never parsed into a reading."""

import socket
import time

import numpy as np

from rss_pin.hardware.clients import DriveClient, RDTClient
from rss_pin.hardware.protocol import (
    COMMAND_MAGIC,
    ENABLE,
    FEEDBACK_MAGIC,
    RDT_START,
    pack_drive,
    pack_rdt,
    unpack_drive,
    unpack_rdt_request,
)


def _server():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    return s


def _settle(poll):
    time.sleep(0.05)
    return poll()


def test_rdt_client_counts_gaps_duplicates_reordering_and_wrong_sizes():
    srv = _server()
    cfg = {"host": "127.0.0.1", "port": srv.getsockname()[1], "counts_per_force": 1e6, "counts_per_torque": 1e3,
           "range": [100.0] * 3 + [10.0] * 3}
    c = RDTClient("slide", cfg)
    c.start()
    data, addr = srv.recvfrom(64)
    assert unpack_rdt_request(data) == (RDT_START, 0)
    counts = [1_000_000, -2_000_000, 0, 1000, 0, -500]
    for seq in (1, 2, 5, 4, 5, 6):  # 3 and 4 lost (4 arrives late: stale), 5 twice
        srv.sendto(pack_rdt(seq, seq, 0, counts), addr)
    srv.sendto(b"\0" * 35, addr)
    assert _settle(c.poll)
    assert (c.lost, c.stale, c.bad_size, c.received) == (2, 2, 1, 6)
    np.testing.assert_allclose(c.wrench, [1.0, -2.0, 0.0, 1.0, 0.0, -0.5])
    assert c.at_range() == -1
    srv.sendto(pack_rdt(7, 7, 0x4, [100_000_000, 0, 0, 0, 0, 0]), addr)
    assert _settle(c.poll) and c.status == 0x4 and c.at_range() == 0
    assert not _settle(c.poll)  # nothing new
    c.close()
    srv.close()


def test_drive_client_refuses_bad_feedback_and_keeps_the_newest():
    srv = _server()
    c = DriveClient("slide", {"host": "127.0.0.1", "port": srv.getsockname()[1]})
    for _ in range(3):
        c.send(ENABLE, np.arange(7), 123)
    msgs = []
    for _ in range(3):
        data, addr = srv.recvfrom(64)
        msgs.append(unpack_drive(data, COMMAND_MAGIC))
    assert [m.sequence for m in msgs] == [1, 2, 3] and msgs[0].positions == tuple(range(7))
    good = [pack_drive(FEEDBACK_MAGIC, 1, seq, 99, [seq] * 7) for seq in (1, 3, 2, 3)]
    for g in good:
        srv.sendto(g, addr)
    srv.sendto(good[0][:-1], addr)  # short
    srv.sendto(good[0][:-1] + bytes([good[0][-1] ^ 1]), addr)  # bad CRC
    srv.sendto(pack_drive(COMMAND_MAGIC, 1, 9, 99, [0] * 7), addr)  # a command, not feedback
    assert _settle(c.poll)
    assert c.feedback.sequence == 3 and c.feedback.positions == (3,) * 7
    assert (c.received, c.stale, c.bad) == (4, 2, 3)
    c.close()
    srv.close()


def test_a_drives_wait_is_the_time_its_oldest_unanswered_command_has_waited():
    """The feedback watchdog's measure: a burst of commands (late ticks run back to back) has
    waited only as long as its first; an answer to the newest clears it; the oldest kept of more
    than 64 unanswered counts."""
    srv = _server()
    c = DriveClient("slide", {"host": "127.0.0.1", "port": srv.getsockname()[1]})
    assert c.waiting_ns(time.monotonic_ns()) == 0  # nothing sent
    t0 = time.monotonic_ns()
    for _ in range(10):
        c.send(ENABLE, np.arange(7), 123)
    first = c.sent[1]
    now = time.monotonic_ns()
    assert 0 <= c.waiting_ns(now) == now - first < now - t0 + 1
    data, addr = srv.recvfrom(64)
    srv.sendto(pack_drive(FEEDBACK_MAGIC, 1, 4, 99, [0] * 7), addr)  # answers up to the 4th
    assert _settle(c.poll)
    later = time.monotonic_ns()
    assert c.waiting_ns(later) == later - c.sent[5]
    srv.sendto(pack_drive(FEEDBACK_MAGIC, 1, 10, 99, [0] * 7), addr)
    assert _settle(c.poll) and c.waiting_ns(time.monotonic_ns()) == 0
    for _ in range(100):
        c.send(ENABLE, np.arange(7), 123)
    now = time.monotonic_ns()
    assert c.waiting_ns(now) == now - c.sent[c.sequence - 63]
    c.close()
    srv.close()
