"""The lab run's log, written as it runs so that a crash loses at most the last part.

``RUN.parquet`` is a Parquet *dataset*: a folder of parts ``part-000000.parquet``, ... of at most
``log.flush`` seconds each, written by a thread of their own (the loop only fills rows) and renamed
into place whole, so every part in the folder is complete; pyarrow, pandas, polars and DuckDB read
the folder as one table (``pandas.read_parquet("RUN.parquet")``). Beside the parts, files that
those readers skip (their names start with ``_``): ``_events.jsonl`` (the run's events -- holds,
resumes, the tare, its end -- one JSON object a line, written as they happen) and, after a clean
end, ``_summary.json``. Every part carries the run's configuration in its Parquet metadata.
:func:`read_run_log` reads it back.
"""

from __future__ import annotations

import json
import os
import queue
import threading
from pathlib import Path

import numpy as np

from ..errors import InputFileError, OutputFileError


class RunLogWriter:
    """Rows of ``columns`` to the folder ``path``, a part every ``rows_per_part`` rows.

    :meth:`row` hands out the next row (zeros) to fill in place; the part is queued for writing
    when full. :meth:`event` appends a line to ``_events.jsonl`` at once. :meth:`close` writes the
    last part and the summary.
    """

    def __init__(self, path, columns, meta: dict, rows_per_part: int, cpus=None):
        self.path = Path(path)
        self.cpus = cpus  # the writer thread's CPUs (None: as it inherits them)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise OutputFileError(self.path, "exists; a run log is never overwritten (choose another name)")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._events = open(self.path / "_events.jsonl", "a", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise OutputFileError(self.path, exc.strerror or str(exc)) from None
        self.columns = list(columns)
        self.meta = {"rss_pin": json.dumps({"kind": "lab", **meta})}
        self.n = rows_per_part
        self._block = np.zeros((self.n, len(self.columns)))
        self._k = 0
        self.parts = 0
        self.rows = 0
        self.error: Exception | None = None
        self._queue: queue.Queue = queue.Queue()
        import pyarrow.parquet  # noqa: F401  (here, not in the thread: an import holds the GIL for tens of ms)

        self._thread = threading.Thread(target=self._writer, name="rss-pin-log", daemon=True)
        self._thread.start()

    def row(self) -> np.ndarray:
        """The next row to fill (it counts as written)."""
        if self._k == self.n:
            self._flush()
        r = self._block[self._k]
        self._k += 1
        self.rows += 1
        return r

    def _flush(self) -> None:
        if self._k:
            self._queue.put((self.parts, self._block[: self._k]))
            self.parts += 1
        self._block = np.zeros((self.n, len(self.columns)))
        self._k = 0

    def _writer(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        _background(self.cpus)
        while True:
            item = self._queue.get()
            if item is None:
                return
            k, block = item
            try:
                cols = np.ascontiguousarray(block.T)  # (one copy; then a column is a view)
                table = pa.Table.from_arrays([pa.array(c) for c in cols], names=self.columns)
                tmp = self.path / f".part-{k:06d}.parquet.tmp"  # readers skip dot-files
                pq.write_table(table.replace_schema_metadata(self.meta), tmp)
                os.replace(tmp, self.path / f"part-{k:06d}.parquet")
            except Exception as exc:  # kept for close() to raise: the loop must not stop mid-tick
                self.error = exc

    def event(self, **fields) -> None:
        self._events.write(json.dumps(fields) + "\n")
        self._events.flush()

    def close(self, summary: dict | None = None) -> None:
        self._flush()
        self._queue.put(None)
        self._thread.join()
        self._events.close()
        if summary is not None:
            tmp = self.path / "_summary.json.tmp"
            tmp.write_text(json.dumps(summary, indent=1, default=float))
            os.replace(tmp, self.path / "_summary.json")
        if self.error is not None:
            raise OutputFileError(self.path, f"a part could not be written: {self.error}")


def _background(cpus) -> None:
    """The calling thread as work beside a real-time loop: at normal priority (a thread starts at
    its parent's SCHED_FIFO, and a part's write at that priority holds its core from the loop, or
    the emulator beside it, for milliseconds), and on ``cpus`` when given."""
    try:
        if os.sched_getscheduler(0) != os.SCHED_OTHER:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        if cpus is not None:
            os.sched_setaffinity(0, cpus)
    except (OSError, AttributeError):  # (not Linux, or a cpuset without them: as it was)
        pass


def read_run_log(path) -> tuple[dict, dict, list, dict | None]:
    """``(columns, meta, events, summary)`` of a lab run's log: every column (NumPy arrays) over
    every complete part, in order; the run's configuration; its events; its summary (``None``
    after a crash)."""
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
    return cols, meta, events, summary
