"""The lab run's log, written as it runs so that a crash loses at most the last part.

``RUN.parquet`` is a Parquet *dataset*: a folder of parts ``part-000000.parquet``, ... of at most
``log.flush`` seconds each, written by a process of their own (the loop only fills rows, in memory
the two share) and renamed into place whole, so every part in the folder is complete; pyarrow,
pandas, polars and DuckDB read the folder as one table (``pandas.read_parquet("RUN.parquet")``).
Beside the parts, files that those readers skip (their names start with ``_``): ``_events.jsonl``
(the run's events -- holds, resumes, the tare, its end -- one JSON object a line, written as they
happen) and, after a clean end, ``_summary.json``. Every part carries the run's configuration in
its Parquet metadata. :func:`read_run_log` reads it back.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from multiprocessing import resource_tracker, shared_memory
from multiprocessing.connection import Connection
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputFileError, OutputFileError
from .config import set_normal

SLOTS = 4  # parts the loop and the writer share: the writer may fall this many parts behind


class RunLogWriter:
    """Rows of ``columns`` to the folder ``path``, a part every ``rows_per_part`` rows.

    :meth:`row` hands out the next row (zeros) to fill in place; a full part is handed to the
    writer. :meth:`event` appends a line to ``_events.jsonl`` at once. :meth:`close` writes the
    last part and the summary.

    The writer is a process of its own (``cpus``: the CPUs it runs on), which reads the parts
    from memory the two share: a thread would share the loop's GIL, and a part's conversion and
    write held it from the loop for up to 0.5 ms at a time -- for several ms when the writer's
    core was busy beside it, so that a lab run's missed deadlines gathered just after each part.
    Handing over a part costs the loop its copy into a slot and a message
    of four numbers. Should the writer fall ``SLOTS`` parts behind, the next part goes over the
    pipe whole: nothing is lost (the loop may then wait for the pipe).
    """

    def __init__(self, path, columns, meta: dict, rows_per_part: int, cpus=None, wait: bool = True):
        self.path = Path(path)
        self.cpus = cpus
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise OutputFileError(self.path, "exists; a run log is never overwritten (choose another name)")
        self._made = not self.path.exists()  # (a folder of the caller's own, empty, is left to it)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._events = open(self.path / "_events.jsonl", "a", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise OutputFileError(self.path, exc.strerror or str(exc)) from None
        self.columns = list(columns)
        self.meta = {"rss_pin": json.dumps({"kind": "lab", **meta})}
        self.n = rows_per_part
        shape = (SLOTS, self.n, len(self.columns))
        self._shm = shared_memory.SharedMemory(create=True, size=max(8, int(np.prod(shape)) * 8))
        self._slots = np.ndarray(shape, float, buffer=self._shm.buf)
        self._slots[:] = 0.0  # (its pages touched here, not in the loop)
        self._free = list(range(SLOTS))
        # the rows handed out are the loop's own (a part's block), copied to a slot when full: a
        # row kept past close() must not point into memory that is gone
        self._block = np.zeros((self.n, len(self.columns)))
        self._k = 0
        self.parts = 0
        self.rows = 0
        self.piped = 0  # parts sent over the pipe whole (the writer behind by every slot)
        self.error: str | None = None
        # a fresh interpreter (not multiprocessing's spawn, which runs the caller's main module
        # again: a script without a main guard would start its run twice), talking over a socket pair
        mine, theirs = socket.socketpair()
        spec = {"shm": self._shm.name, "shape": shape, "columns": self.columns, "path": str(self.path),
                "meta": self.meta}
        self._proc = subprocess.Popen([sys.executable, "-c", "from rss_pin.hardware.runlog import _writer_entry; "
                                       "_writer_entry()", str(theirs.fileno()), json.dumps(spec)],
                                      pass_fds=(theirs.fileno(),))
        theirs.close()
        self._conn = Connection(mine.detach())
        # at once, before its interpreter has started (it and the threads it makes inherit this):
        # it starts on the loop's CPUs, at its priority
        _background(cpus, self._proc.pid)
        self._ready = self._released = False
        if wait:
            self.wait_ready()

    def wait_ready(self, timeout: float = 60.0) -> None:
        """Wait until the writer process has set itself up: a loop begins after it.

        Its imports take a core for a second or so; ``wait=False`` at creation leaves this call to the
        caller, who may set up meanwhile.

        Args:
            timeout: How long to wait [s].

        Raises:
            OutputFileError: The writer did not start (the log is discarded).
        """
        if self._ready:
            return
        try:
            self._ready = self._conn.poll(timeout) and self._conn.recv() == ("ready", None)
        except (EOFError, OSError):
            self._ready = False
        if not self._ready:
            self.discard()
            raise OutputFileError(self.path, "the log's writer process did not start")

    def row(self) -> np.ndarray:
        """The next row to fill; it counts as written.

        Returns:
            The row, a view into the current part.
        """
        if self._k == self.n:
            self._flush()
        r = self._block[self._k]
        self._k += 1
        self.rows += 1
        return r

    def _collect(self, ended: bool = False) -> None:
        """What the writer said, without waiting: the slots it is done with, its errors (its end
        of the pipe closed is an error unless it has ``ended``)."""
        try:
            while self._conn.poll():
                kind, x = self._conn.recv()
                if kind == "free":
                    self._free.append(x)
                else:
                    self.error = x
        except (EOFError, OSError):
            if self.error is None and not ended:
                self.error = "the writer process is gone"

    def _flush(self) -> None:
        if self._k:
            self._collect()
            try:
                if self._free:
                    slot = self._free.pop(0)
                    self._slots[slot][: self._k] = self._block[: self._k]
                    self._conn.send(("part", self.parts, slot, self._k))
                else:  # the writer behind by every slot: this part over the pipe
                    self._conn.send(("rows", self.parts, None, self._block[: self._k]))
                    self.piped += 1
            except OSError:
                if self.error is None:
                    self.error = "the writer process is gone"
            self.parts += 1
            self._block = np.zeros((self.n, len(self.columns)))
        self._k = 0

    def event(self, **fields) -> None:
        """Write an event to ``_events.jsonl`` at once.

        Args:
            **fields: The event's fields (``t``, ``event`` and what it carries), as JSON.
        """
        self._events.write(json.dumps(fields) + "\n")
        self._events.flush()

    def close(self, summary: dict | None = None) -> None:
        """Write the last part, stop the writer, and write the summary.

        Args:
            summary: The run's summary (``None``: none yet).

        Raises:
            OutputFileError: A part could not be written.
        """
        self._flush()
        try:
            self._conn.send(None)
        except OSError:
            pass
        self._proc.wait()
        self._collect(ended=True)
        if self._proc.returncode and self.error is None:
            self.error = f"the writer process ended with {self._proc.returncode}"
        self._release()
        if summary is not None:
            self.write_summary(summary)
        if self.error is not None:
            raise OutputFileError(self.path, f"a part could not be written: {self.error}")

    def write_summary(self, summary: dict) -> None:
        """Write the run's ``summary`` beside its parts (``_summary.json``, replaced whole).

        Args:
            summary: The summary, numbers and what JSON holds.
        """
        tmp = self.path / "_summary.json.tmp"
        tmp.write_text(json.dumps(summary, indent=1, default=float))
        os.replace(tmp, self.path / "_summary.json")

    def discard(self) -> None:
        """The log of a run that never began, taken back: its writer stopped and, when no row and
        no event was written, what it made removed (its events file; its folder, if it made it) --
        a run that fails in its set-up leaves no log behind, and its name stays free (a log is never
        overwritten). Once; then nothing."""
        if self._released:
            return
        self._proc.kill()
        self._proc.wait()
        self._release()
        if self.rows == 0 and self.parts == 0:
            ev = self.path / "_events.jsonl"
            try:
                if ev.stat().st_size == 0:
                    ev.unlink()
                if self._made:
                    self.path.rmdir()  # (only if empty)
            except OSError:
                pass

    def _release(self) -> None:
        """After the writer process has ended: the pipe closed, the shared memory freed, the events
        closed."""
        self._released = True
        self._conn.close()
        del self._slots
        self._shm.close()
        self._shm.unlink()
        self._events.close()


def _writer_entry() -> None:
    """``python -c`` of the writer process: ``argv`` = [the socket's fd, the spec as JSON]."""
    spec = json.loads(sys.argv[2])
    _writer_main(Connection(int(sys.argv[1])), spec["shm"], tuple(spec["shape"]), spec["columns"], spec["path"],
                 spec["meta"])


def _writer_main(conn, shm_name: str, shape, columns, path: str, meta: dict) -> None:
    """The writer process: each part the loop hands over, converted and written whole, its shared
    slot given back. It ends at ``None``, or when the loop's process is gone (a crash: what it
    handed over is written first)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    shm = shared_memory.SharedMemory(name=shm_name)
    # the loop's process owns and unlinks it: untracked here, or this process's own resource tracker
    # would unlink it when it ends (Python < 3.13 tracks every attach; 3.13 has track=False)
    resource_tracker.unregister(shm._name, "shared_memory")
    slots = np.ndarray(shape, float, buffer=shm.buf)
    path = Path(path)
    pa.array(slots[0, :, 0])  # (pyarrow's first conversion sets itself up: not in the first part)
    _say(conn, ("ready", None))
    block = None
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            break
        if msg is None:
            break
        kind, k, slot, rows = msg
        block = slots[slot][:rows] if kind == "part" else rows
        try:
            cols = np.ascontiguousarray(block.T)  # (one copy; then a column is a view)
            table = pa.Table.from_arrays([pa.array(c) for c in cols], names=columns)
            tmp = path / f".part-{k:06d}.parquet.tmp"  # readers skip dot-files
            pq.write_table(table.replace_schema_metadata(meta), tmp)
            os.replace(tmp, path / f"part-{k:06d}.parquet")
        except Exception as exc:  # said to the loop, which raises it at close(): it must not stop mid-tick
            _say(conn, ("error", f"{type(exc).__name__}: {exc}"))
        if kind == "part":
            _say(conn, ("free", slot))
    del block, slots
    shm.close()


def _say(conn, msg) -> None:
    try:
        conn.send(msg)
    except OSError:  # the loop's process is gone
        pass


def _background(cpus, pid: int = 0) -> None:
    """The process ``pid`` (0: the caller) as work beside a real-time loop: at normal priority (it
    starts at its parent's SCHED_FIFO, and a part's write at that priority holds its core from the
    loop, or the emulator beside it, for milliseconds), and on ``cpus`` when given."""
    set_normal(pid)
    try:
        if cpus is not None:
            os.sched_setaffinity(pid, cpus)
    except (OSError, AttributeError):  # (not Linux, or a cpuset without them: as it was)
        pass


class RunLog(NamedTuple):
    """A lab run's log, as :func:`read_run_log` reads it (it unpacks as the four fields).

    Attributes:
        columns: Every column, NumPy arrays over every complete part, in order.
        meta: The run's metadata: its configuration, columns, mode names, rate.
        events: Its events (holds, resumes, the preparation's results), in order.
        summary: Its summary (``None`` after a crash).
    """

    columns: dict
    meta: dict
    events: list
    summary: dict | None

    def to_pandas(self):
        """The columns as a table, ``mode`` a categorical of the modes' names.

        Returns:
            A ``pandas.DataFrame``, a row a tick.
        """
        import pandas as pd

        frame = pd.DataFrame(self.columns)
        if "mode" in frame:
            names = list(self.meta.get("modes") or ())
            codes = frame["mode"].to_numpy().astype(int)
            frame["mode"] = pd.Categorical.from_codes(codes, categories=names) if names else codes
        return frame

    def events_frame(self):
        """The events as a table, one row an event (its keys the columns).

        Returns:
            A ``pandas.DataFrame``.
        """
        import pandas as pd

        return pd.DataFrame(self.events)


def read_run_log(path) -> RunLog:
    """Read a lab run's log.

    Args:
        path: The log's folder.

    Returns:
        :class:`RunLog` ``(columns, meta, events, summary)``: every column (NumPy arrays) over every
        complete part, in order; the run's configuration; its events; its summary (``None`` after a
        crash). ``.to_pandas()`` gives the columns as a table.

    Raises:
        InputFileError: The folder holds no parts, or a part cannot be read.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    parts = sorted(path.glob("part-*.parquet")) if path.is_dir() else []
    if not parts:
        raise InputFileError(path, None, None, "not a lab run log (a folder of part-*.parquet)")
    tables = []
    for p in parts:
        try:
            tables.append(pq.read_table(p))
        except Exception as exc:
            raise InputFileError(p, None, None, f"unreadable part: {exc}") from None
    import pyarrow as pa

    table = pa.concat_tables(tables)
    meta = json.loads((table.schema.metadata or {}).get(b"rss_pin", b"{}"))
    cols = {c: table.column(c).to_numpy() for c in table.column_names}
    events = []
    ev = path / "_events.jsonl"
    if ev.exists():
        for line in ev.read_text(encoding="utf-8").splitlines():
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError:  # a line cut by a crash
                break
    sm = path / "_summary.json"
    summary = json.loads(sm.read_text()) if sm.exists() else None
    return RunLog(cols, meta, events, summary)
