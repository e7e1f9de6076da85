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
