"""Running a sweep on ``dask.distributed``: resumable, every finished point kept.

Each point is one task (:func:`~rss_pin.sweep.jobs.run_point`), submitted to a Dask cluster -- a
:class:`distributed.LocalCluster` of worker processes on this machine (bound to 127.0.0.1), or any
cluster at ``scheduler`` -- and collected as it finishes. A finished point is appended at once to
the journal beside the results (``RESULTS.parquet.journal``: one JSON line a point, flushed and
synced), keyed by the job, its base, the point and rss_pin's version; the Parquet file is rewritten
from it (atomically) every few seconds and at the end, rows in the sweep's point order. A rerun of
the same sweep reads what is kept and computes only what is missing or failed; an interrupted sweep (Ctrl-C)
writes what has finished before it stops; a worker that dies takes its running task with it and
Dask runs that task again on another worker (a point is kept once, whatever ran twice).
"""

from __future__ import annotations

import json
import logging
import os
import time
from contextlib import contextmanager

from .. import __version__
from ..io import writable
from .jobs import JOBS, run_point
from .spec import Sweep, load_sweep, point_key

REWRITE_SECONDS = 5.0


class Store:
    """The results of one output path: the journal (the truth) and the Parquet file made from it."""

    def __init__(self, out):
        self.out = writable(out)
        self.journal = self.out.with_name(self.out.name + ".journal")
        writable(self.journal)

    def load(self) -> dict[str, dict]:
        """Every kept row by key: the Parquet file's, then the journal's.

        A torn last line of the journal, from a crash mid-write, is ignored.

        Returns:
            ``{key: row}``.
        """
        rows = {}
        if self.out.exists():
            import pyarrow.parquet as pq

            try:
                for row in pq.read_table(self.out).to_pylist():
                    rows[row["key"]] = row
            except Exception:  # noqa: BLE001 - a torn or foreign file: the journal still holds the rows
                pass
        if self.journal.exists():
            for line in self.journal.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue
                rows[row["key"]] = row
        return rows

    def add(self, row: dict, handle) -> None:
        """Append a row to the journal, synced to disk.

        Args:
            row: The point's figures.
            handle: The journal, open for appending.
        """
        handle.write(json.dumps(row) + "\n")
        handle.flush()
        os.fsync(handle.fileno())

    def write(self, rows: list[dict]) -> None:
        """Write every row to the Parquet file, replacing it whole.

        Args:
            rows: The rows.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        tmp = self.out.with_name(self.out.name + ".tmp")
        pq.write_table(pa.Table.from_pylist(rows), tmp)
        os.replace(tmp, self.out)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client``, to a cluster or to a new local one.

    The local cluster has ``workers`` single-threaded processes on 127.0.0.1, without a dashboard,
    and is closed on exit.

    Args:
        scheduler: The address of a running cluster's scheduler.
        workers: The local cluster's processes (default: one per core).

    Returns:
        The client.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout="20s")
        try:
            yield client
        finally:
            client.close()
        return
    # Python-heavy tasks of many small arrays (a docking's ticks) ran 20-40 % slower in a worker than
    # in this process: the workers' statistical profiler (every thread's stack every 10 ms, under the
    # GIL) and glibc returning freed memory at 64 KiB (Dask's MALLOC_TRIM_THRESHOLD_) cost that; a
    # local cluster runs without the profiler and trims at 128 MiB. Its monitors (the system's every
    # 0.5 s, the workers' memory every 0.1 s, the event loop's tick every 20 ms) wake under the GIL
    # too: on 2 cores a task ran another 10-20 % slower with them; here they look every few seconds.
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": 128 * 2**20,
                          "distributed.admin.system-monitor.interval": "10s",
                          "distributed.worker.memory.monitor-interval": "10s",
                          "distributed.admin.tick.interval": "2s"}):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_sweep(sweep, out, *, scheduler: str | None = None, workers: int | None = None, progress: bool = False,
              on_result=None) -> dict:
    """Run a sweep into a Parquet file, resuming what the file already holds.

    Args:
        sweep: A :class:`~rss_pin.sweep.spec.Sweep`, a mapping or a YAML path.
        out: The Parquet file of results (its journal beside it).
        scheduler: The address of a Dask cluster (default: a local one).
        workers: The local cluster's processes (default: one per core); 0 runs serially, without Dask.
        progress: Print a progress bar.
        on_result: Called with each point's row as it finishes.

    Returns:
        ``{"points", "computed", "found", "failed", "first_error", "out"}``: ``found`` counts the
        points kept from before (a failed point is not kept as done: it runs again), ``failed``
        the points whose row has an error, the first of them in the sweep's order named by
        ``first_error``.

    Raises:
        ConfigError: The sweep, or one of its points, is wrong.
        OutputFileError: ``out`` cannot be written.
    """
    sweep = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    store = Store(out)
    points = sweep.points()
    keys = [point_key(sweep.job, sweep.base, p, __version__) for p in points]
    kept = store.load()
    # a point that failed is kept (its error in the table) but not done: a rerun retries it
    done = {k for k, row in kept.items() if not row.get("error")}
    found = sum(k in done for k in set(keys))
    todo = {k: p for k, p in zip(keys, points, strict=True) if k not in done}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(set(keys)), initial=found, unit="point", desc=f"sweep {sweep.job}", mininterval=0.5)

    def finish(key, point, figures, handle):
        row = {**point, **figures, "job": sweep.job, "key": key, "version": __version__}
        store.add(row, handle)
        kept[key] = row
        if bar:
            bar.update(1)
        if on_result is not None:
            on_result(row)

    def rows():
        return [kept[k] for k in dict.fromkeys(keys) if k in kept]

    last = time.monotonic()
    computed = 0
    try:
        with store.journal.open("a", encoding="utf-8") as handle:
            if workers == 0:
                for key, point in todo.items():
                    finish(key, point, run_point(sweep.job, sweep.base, point, sweep.source), handle)
                    computed += 1
            elif todo:
                from distributed import as_completed

                with dask_client(scheduler, workers) as client:
                    futures = {client.submit(run_point, sweep.job, sweep.base, p, sweep.source, key=f"{sweep.job}-{k}",
                                             pure=False, retries=2): k for k, p in todo.items()}
                    for fut in as_completed(futures):
                        key = futures[fut]
                        finish(key, todo[key], fut.result(), handle)
                        computed += 1
                        if time.monotonic() - last > REWRITE_SECONDS:
                            store.write(rows())
                            last = time.monotonic()
    finally:  # interrupted or not, what has finished is written
        if bar:
            bar.close()
        if kept:
            store.write(rows())
    failed = [kept[k] for k in dict.fromkeys(keys) if k in kept and kept[k].get("error")]
    return {"points": len(set(keys)), "computed": computed, "found": found, "failed": len(failed),
            "first_error": failed[0]["error"] if failed else None, "out": str(store.out)}


__all__ = ["JOBS", "Store", "dask_client", "run_sweep"]
