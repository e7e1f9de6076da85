"""rss_pin.viz.live: the live view -- a process of its own, fed the newest row through a
sequence-locked slot; seen in a real browser; a run with ``--view`` logs what a run without it does.
"""

import os
import threading
import urllib.request

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import open_page, poll, screen_region

from rss_pin.cli import main
from rss_pin.errors import RssPinError
from rss_pin.simulator.loop import COLUMNS, dock
from rss_pin.viz.live import LiveView, _read_seq


def test_slot_reads_only_whole_rows():
    slot = np.array([0.0, 1.0, 2.0])
    assert _read_seq(slot) is None  # nothing pushed yet
    slot[0] = 3.0  # odd: a write in progress
    assert _read_seq(slot) is None
    slot[0] = 4.0
    seq, row = _read_seq(slot)
    assert seq == 4.0 and row.tolist() == [1.0, 2.0]


def test_a_push_under_a_racing_reader_is_never_torn():
    """A reader polling while a writer pushes rows whose entries are all equal: every row it
    reads is one of the pushed rows, never half of two."""
    view = LiveView.__new__(LiveView)
    view._slot = np.zeros(9)
    view._idx = np.arange(8)
    view._pace = False
    done = threading.Event()
    seen = []

    def reader():
        while not done.is_set():
            got = _read_seq(view._slot)
            if got is not None:
                seen.append(got[1])

    th = threading.Thread(target=reader)
    th.start()
    for k in range(1, 20001):
        view.push(np.full(8, float(k)))
    done.set()
    th.join()
    assert seen and all(np.all(r == r[0]) for r in seen)


def test_the_view_ends_with_its_loop_process(tmp_path):
    """A loop killed with -9 leaves no view behind: its process sees its parent gone and stops,
    its port closed."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "loop.py"
    script.write_text(
        "import time\n"
        "from rss_pin.simulator.loop import COLUMNS\n"
        "from rss_pin.viz.live import LiveView\n"
        "v = LiveView('dock', COLUMNS, port=0)\n"
        "print(v.url, v._proc.pid, flush=True)\n"
        "time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        url, pid = p.stdout.readline().split()
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200
        p.send_signal(signal.SIGKILL)
        p.wait(10)
        end = time.monotonic() + 20
        while time.monotonic() < end:
            try:
                os.kill(int(pid), 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            pytest.fail("the view's process outlived its loop's")
    finally:
        p.kill()


def test_columns_are_checked():
    with pytest.raises(RssPinError, match="lack the column 'slide_fb_aux'"):
        LiveView("lab", COLUMNS, port=0)


@pytest.fixture(scope="module")
def short_dock():
    return dock({"duration": 2.5})


def test_live_view_in_a_browser(short_dock, browser):
    data = short_dock.data
    with LiveView("dock", COLUMNS, port=0) as view:
        assert view.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(view.url, timeout=10) as r:
            assert r.status == 200 and "<title>Viser</title>" in r.read().decode()
        view.push(data[125])  # t = 0.50 s
        page = open_page(browser, view.url)
        try:
            page.get_by_text("t = 0.50 s").wait_for(timeout=60_000)
            first = poll(lambda: (lambda r: r if (r < 200).mean() > 0.05 else None)(screen_region(page)), 60,
                         "the platforms to be drawn")
            view.push(data[-1])  # the contact, 2 s on: the slide has come 10 cm closer
            page.get_by_text(f"t = {data[-1, 0]:.2f} s").wait_for(timeout=60_000)
            poll(lambda: True if (np.abs(screen_region(page) - first) > 40).mean() > 0.002 else None, 60,
                 "the scene to follow the pushed row")
        finally:
            page.close()


def test_dock_with_view_logs_what_a_dock_without_does(tmp_path, capsys):
    cfg = tmp_path / "dock.yaml"
    cfg.write_text("duration: 0.6\n")
    assert main(["dock", str(cfg), "--out", str(tmp_path / "a.parquet")]) == 0
    assert main(["dock", str(cfg), "--out", str(tmp_path / "b.parquet"), "--view", "0"]) == 0
    assert "live view at http://127.0.0.1:" in capsys.readouterr().err
    a, b = pq.read_table(tmp_path / "a.parquet"), pq.read_table(tmp_path / "b.parquet")
    assert a.column_names == b.column_names and a.num_rows == b.num_rows
    for c in a.column_names:  # (two runs in one process agree to their last bits, not always in them)
        np.testing.assert_allclose(a.column(c).to_numpy(), b.column(c).to_numpy(), rtol=1e-12, atol=1e-12,
                                   err_msg=c)
