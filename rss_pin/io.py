"""CSV tables in and out, with errors that name the file, the line and the column."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import InputFileError


def read_table(path, required: Sequence[str]) -> dict[str, np.ndarray]:
    """Read a CSV with a header row; return the ``required`` columns as float arrays.

    Extra columns are ignored. A missing file or column, a short row, or a value that is not a
    finite number raises :class:`InputFileError` naming the line (header = line 1) and column.
    """
    path = Path(path)
    try:
        handle = path.open(newline="")
    except OSError as exc:
        raise InputFileError(path, None, None, f"cannot open: {exc.strerror}") from None
    with handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None:
            raise InputFileError(path, 1, None, "empty file: expected a header row")
        header = [h.strip() for h in header]
        missing = [c for c in required if c not in header]
        if missing:
            raise InputFileError(path, 1, missing[0],
                                 f"missing column (header has {', '.join(header)})")
        idx = [header.index(c) for c in required]
        rows = []
        for line, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            if len(row) < len(header):
                raise InputFileError(path, line, header[len(row)] if len(row) < len(header) else None,
                                     f"row has {len(row)} fields, header has {len(header)}")
            values = []
            for c, i in zip(required, idx, strict=False):
                text = row[i].strip()
                try:
                    v = float(text)
                except ValueError:
                    raise InputFileError(path, line, c, f"{text!r} is not a number") from None
                if not math.isfinite(v):
                    raise InputFileError(path, line, c, f"{text!r} is not a finite number")
                values.append(v)
            rows.append(values)
    if not rows:
        raise InputFileError(path, None, None, "no data rows")
    data = np.array(rows)
    return {c: data[:, k] for k, c in enumerate(required)}


def write_table(path, columns: Sequence[str], data: np.ndarray, fmt: str = "%.12g") -> None:
    """Write ``data`` (rows x len(columns)) as CSV with a header row; refuses non-finite values."""
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != len(columns):
        raise ValueError(f"data has shape {data.shape}, expected (N, {len(columns)})")
    if not np.isfinite(data).all():
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise ValueError(f"refusing to write non-finite value in row {r}, column {columns[c]!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt=fmt)


LOG_COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


def read_sensor_log(path, quaternion_tolerance: float = 1e-3):
    """Read a sensor log (CSV, or Parquet by suffix) with columns :data:`LOG_COLUMNS`.

    Returns a :class:`rss_pin.zerog.synthetic.SensorLog`. A missing column, a non-number or NaN, time
    not increasing, or a quaternion whose norm is off 1 by more than ``quaternion_tolerance``
    raises :class:`InputFileError` naming the line (header = line 1) and column.
    """
    from .zerog.synthetic import SensorLog

    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(path)
        except Exception as exc:
            raise InputFileError(path, None, None, f"cannot read Parquet: {exc}") from None
        missing = [c for c in LOG_COLUMNS if c not in table.column_names]
        if missing:
            raise InputFileError(path, None, missing[0], "missing column")
        cols = {c: table.column(c).to_numpy().astype(float) for c in LOG_COLUMNS}
        for c, v in cols.items():
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                raise InputFileError(path, int(bad[0]) + 2, c, f"{v[bad[0]]!r} is not a finite number")
    else:
        cols = read_table(path, LOG_COLUMNS)
    t = cols["t"]
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = int(back[0])
        raise InputFileError(path, k + 3, "t", f"time does not increase ({t[k]!r} then {t[k + 1]!r})")
    q = np.column_stack([cols[c] for c in ("qw", "qx", "qy", "qz")])
    norm = np.linalg.norm(q, axis=1)
    off = np.flatnonzero(np.abs(norm - 1.0) > quaternion_tolerance)
    if off.size:
        k = int(off[0])
        raise InputFileError(path, k + 2, "qw", f"quaternion norm {norm[k]:.6g} is not 1")
    return SensorLog(t, np.column_stack([cols[c] for c in ("x", "y", "z")]), q / norm[:, None],
                     np.column_stack([cols[c] for c in ("fx", "fy", "fz", "tx", "ty", "tz")]))


def write_sensor_log(path, log) -> Path:
    """Write a :class:`~rss_pin.zerog.synthetic.SensorLog` as CSV, or Parquet by suffix."""
    path = Path(path)
    data = np.column_stack([log.t, log.position, log.quaternion, log.wrench])
    if path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table({c: data[:, k] for k, c in enumerate(LOG_COLUMNS)}), path)
    else:
        write_table(path, LOG_COLUMNS, data, fmt="%.12g")
    return path


def saturated_samples(wrench: np.ndarray, force_limit: float, torque_limit: float) -> np.ndarray:
    """``(N,)`` booleans: a channel at (or past) the sensor's range."""
    w = np.abs(np.asarray(wrench, float))
    return (w[:, :3] >= force_limit * (1 - 1e-9)).any(axis=1) | (w[:, 3:] >= torque_limit * (1 - 1e-9)).any(axis=1)
