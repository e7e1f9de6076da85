"""The run log: parts whole or absent, events as they happen, a crash's log readable."""

import numpy as np
import pyarrow.parquet as pq
import pytest

from rss_pin.errors import InputFileError, OutputFileError
from rss_pin.hardware.runlog import RunLogWriter, read_run_log

#: keeps real time: run alone, after the tests that share the cores (make test)
pytestmark = pytest.mark.serial


def test_rows_parts_events_and_summary_round_trip(tmp_path):
    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t", "x"], {"config": {"rate": 10}}, rows_per_part=4)
    for k in range(10):
        r = w.row()
        r[:] = (0.1 * k, k * k)
    w.event(t=0.3, event="hold", reason="test")
    w.close({"ticks": 10})
    assert tuple(r) == (0.9, 81.0)  # a row kept past close() is the loop's own memory, still there
    assert sorted(p.name for p in path.glob("part-*.parquet")) == [f"part-{k:06d}.parquet" for k in range(3)]
    cols, meta, events, summary = read_run_log(path)
    np.testing.assert_array_equal(cols["x"], np.arange(10.0) ** 2)
    assert meta["config"] == {"rate": 10} and events == [{"t": 0.3, "event": "hold", "reason": "test"}]
    assert summary == {"ticks": 10}
    # any Parquet reader takes the folder as one table (it skips the _-files)
    assert pq.read_table(path).num_rows == 10


def test_a_run_log_as_a_table_names_its_modes(tmp_path):
    from rss_pin.hardware.runtime import MODES

    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t", "mode", "x"], {"config": {"rate": 10}, "modes": MODES}, rows_per_part=4)
    modes = [MODES.index(m) for m in ("move", "tare", "run", "run", "stopping", "held")]
    for k, m in enumerate(modes):
        w.row()[:] = (0.1 * k, m, 2.0 * k)
    w.event(t=0.5, event="hold", reason="test")
    w.close({"ticks": 6})
    log = read_run_log(path)
    frame = log.to_pandas()
    assert list(frame.columns) == ["t", "mode", "x"] and len(frame) == 6
    assert list(frame["mode"]) == ["move", "tare", "run", "run", "stopping", "held"]
    assert list(frame["mode"].cat.categories) == list(MODES)
    np.testing.assert_array_equal(frame["x"].to_numpy(), log.columns["x"])
    assert log.events_frame().to_dict("records") == [{"t": 0.5, "event": "hold", "reason": "test"}]


def test_a_log_closed_before_its_first_part_is_empty_and_clean(tmp_path):
    """No row at all (a run that failed before its loop): close() ends the writer without error
    and leaves the events and the summary."""
    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t"], {}, rows_per_part=4)
    w.event(event="end", reason="failed")
    w.close({"ticks": 0})
    assert w._proc.returncode == 0 and not list(path.glob("part-*"))
    assert (path / "_summary.json").exists()


def test_a_writer_behind_by_every_slot_loses_nothing(tmp_path):
    """Parts filled faster than the writer process writes them (here: before it has started):
    past its shared slots they go over the pipe whole, and every row arrives, in order."""
    from rss_pin.hardware.runlog import SLOTS

    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t", "x"], {}, rows_per_part=3)
    for k in range(3 * (SLOTS + 5) + 2):
        w.row()[:] = (k, -k)
    assert w.piped >= 1
    w.close()
    cols, _, _, _ = read_run_log(path)
    n = 3 * (SLOTS + 5) + 2
    np.testing.assert_array_equal(cols["t"], np.arange(n, dtype=float))
    np.testing.assert_array_equal(cols["x"], -np.arange(n, dtype=float))


def test_a_crash_leaves_every_finished_part_readable(tmp_path):
    """A writer never closed (the process killed): the parts queued are whole, a half-written
    part (a dot-file) and a cut event line are skipped."""
    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t"], {}, rows_per_part=5)
    for k in range(12):
        w.row()[0] = k
    w.event(event="hold", reason="x")
    w._conn.close()  # the loop's end of the pipe gone, as in a crash: the writer writes what it has, stops
    assert w._proc.wait(30) == 0
    w._shm.unlink()  # (what the crashed process's resource tracker does)
    (path / ".part-000002.parquet.tmp").write_bytes(b"PAR1 half")
    with open(path / "_events.jsonl", "a") as f:
        f.write('{"event": "he')
    cols, meta, events, summary = read_run_log(path)
    np.testing.assert_array_equal(cols["t"], np.arange(10.0))  # two parts of five
    assert summary is None and events == [{"event": "hold", "reason": "x"}]


def test_an_existing_log_is_never_overwritten(tmp_path):
    path = tmp_path / "run.parquet"
    path.mkdir()
    (path / "part-000000.parquet").write_bytes(b"")
    with pytest.raises(OutputFileError, match="never overwritten"):
        RunLogWriter(path, ["t"], {}, 5)
    f = tmp_path / "file.parquet"
    f.write_text("x")
    with pytest.raises(OutputFileError):
        RunLogWriter(f, ["t"], {}, 5)


def test_a_log_discarded_before_its_first_row_leaves_nothing(tmp_path):
    """A writer started without waiting for its process (``wait=False``: the run sets up
    meanwhile) and discarded -- a run whose set-up failed -- removes the folder it made, so that the
    name is free again; a log with an event in it is kept, and so is an empty folder the caller
    made. ``discard`` twice does nothing."""
    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, ["t"], {}, 4, wait=False)
    assert path.is_dir()
    w.discard()
    w.discard()
    assert not path.exists() and w._proc.returncode is not None
    w = RunLogWriter(path, ["t"], {}, 4, wait=False)  # the same name again, and a whole log in it
    w.wait_ready()
    w.row()[0] = 1.0
    w.close({"ticks": 1})
    assert read_run_log(path)[0]["t"].tolist() == [1.0]
    kept = tmp_path / "kept.parquet"
    w = RunLogWriter(kept, ["t"], {}, 4, wait=False)
    w.event(event="hold", reason="x")
    w.discard()
    assert (kept / "_events.jsonl").read_text().count("hold") == 1
    mine = tmp_path / "mine"  # an empty folder of the caller's: a log may go there, and it stays
    mine.mkdir()
    RunLogWriter(mine, ["t"], {}, 4, wait=False).discard()
    assert mine.is_dir() and not any(mine.iterdir())


def test_not_a_run_log(tmp_path):
    with pytest.raises(InputFileError, match="not a lab run log"):
        read_run_log(tmp_path)
    bad = tmp_path / "bad.parquet"
    bad.mkdir()
    (bad / "part-000000.parquet").write_bytes(b"not parquet")
    with pytest.raises(InputFileError, match="unreadable part"):
        read_run_log(bad)


def test_the_writer_runs_beside_a_realtime_loop_at_normal_priority_on_its_cpus(tmp_path):
    """The writer process starts at its parent's SCHED_FIFO (when the system grants it, as to root)
    and drops to normal priority at once, so that a part's write never holds the loop's core; with
    ``cpus`` it runs on those."""
    import os
    import threading

    from rss_pin.hardware.config import set_realtime

    cpu = min(os.sched_getaffinity(0))
    seen = {}

    def loop():  # the loop's thread, FIFO where allowed
        seen["fifo"] = set_realtime(10)
        w = RunLogWriter(tmp_path / "run.parquet", ["t"], {}, 4, cpus=[cpu])
        w.row()[0] = 1.0
        w._flush()  # a part queued: the writer has started and set itself up before it writes
        for _ in range(200):
            if (tmp_path / "run.parquet" / "part-000000.parquet").exists():
                break
            threading.Event().wait(0.01)
        pid = w._proc.pid
        seen["policy"], seen["cpus"] = os.sched_getscheduler(pid), os.sched_getaffinity(pid)
        seen["loop_policy"] = os.sched_getscheduler(0)
        w.close()

    t = threading.Thread(target=loop)
    t.start()
    t.join()
    assert seen["policy"] == os.SCHED_OTHER and seen["cpus"] == {cpu}
    if os.geteuid() == 0:  # granted to root
        assert seen["fifo"]
    if seen["fifo"]:  # the loop's thread was FIFO, its writer (above) is not
        assert seen["loop_policy"] == os.SCHED_FIFO
