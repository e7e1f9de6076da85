"""CSV tables in and out, and the columns of sensor and run logs, with errors that name the file, the line
and the column."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import ConfigError, InputFileError, NonFiniteInputError, OutputFileError, ShapeError


def _open_text(path: Path):
    """Open a text file for reading: UTF-8, a byte-order mark (Excel's default) dropped."""
    try:
        return path.open(newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise InputFileError(path, None, None, f"cannot open: {exc.strerror}") from None


def _decode_error(path: Path, exc: UnicodeDecodeError) -> InputFileError:
    line = path.read_bytes()[: exc.start].count(b"\n") + 1
    return InputFileError(path, line, None, f"not UTF-8 text (byte 0x{exc.object[exc.start]:02x})")


def read_header(path) -> list[str]:
    """The header row of a CSV, stripped.

    Args:
        path: The CSV file.

    Returns:
        The column names.

    Raises:
        InputFileError: The file is missing, empty or not UTF-8.
    """
    path = Path(path)
    with _open_text(path) as handle:
        try:
            return _header(path, csv.reader(handle))
        except UnicodeDecodeError as exc:
            raise _decode_error(path, exc) from None


def _header(path: Path, reader) -> list[str]:
    """The next row of ``reader`` as a stripped header, or the error of an empty file."""
    header = next(reader, None)
    if header is None:
        raise InputFileError(path, 1, None, "empty file: expected a header row")
    return [h.strip() for h in header]


def read_table(path, required: Sequence[str], *, lines: bool = False):
    """Read the required columns of a CSV with a header row.

    Extra columns are ignored. Blank lines are skipped, not renumbered.

    Args:
        path: The CSV file.
        required: The columns to read.
        lines: Also return the file's line number of each row.

    Returns:
        The columns by name as float arrays; with ``lines``, ``(columns, line numbers)``.

    Raises:
        InputFileError: A missing file or column, a short row, a value that is not a finite number,
            or text that is not UTF-8 (the line, header = line 1, and the column named).
    """
    path = Path(path)
    with _open_text(path) as handle:
        try:
            return _read_rows(path, handle, required, lines)
        except UnicodeDecodeError as exc:
            raise _decode_error(path, exc) from None


def _read_rows(path: Path, handle, required, with_lines: bool):
    reader = csv.reader(handle)
    header = _header(path, reader)
    missing = [c for c in required if c not in header]
    if missing:
        raise InputFileError(path, 1, missing[0], f"missing column (header has {', '.join(header)})")
    idx = [header.index(c) for c in required]
    rows, numbers = [], []
    for row in reader:
        line = reader.line_num
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) < len(header):
            raise InputFileError(path, line, header[len(row)], f"row has {len(row)} fields, header has {len(header)}")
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
        numbers.append(line)
    if not rows:
        raise InputFileError(path, None, None, "no data rows")
    data = np.array(rows)
    cols = {c: data[:, k] for k, c in enumerate(required)}
    return (cols, np.array(numbers)) if with_lines else cols


def log_columns(path) -> tuple[dict, dict, str]:
    """Every numeric column of a run log, its metadata, and the format.

    Args:
        path: A CSV or Parquet log, or a lab run's folder.

    Returns:
        ``(columns, meta, fmt)``: ``fmt`` is ``lab``, ``parquet`` or ``csv``; a CSV's columns are a
        :class:`LazyColumns`, read when asked for.

    Raises:
        InputFileError: The file cannot be opened or read.
    """
    path = Path(path)
    if path.is_dir():
        from .hardware.runlog import read_run_log

        cols, meta, _, _ = read_run_log(path)
        return cols, meta, "lab"
    if not path.exists():
        raise InputFileError(path, None, None, "cannot open: No such file or directory")
    if path.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(path)
        except Exception as exc:
            raise InputFileError(path, None, None, f"cannot read Parquet: {exc}") from None
        meta = json.loads((table.schema.metadata or {}).get(b"rss_pin", b"{}"))
        cols = {}
        for c in table.column_names:
            try:
                cols[c] = table.column(c).to_numpy(zero_copy_only=False).astype(float)
            except (TypeError, ValueError):
                continue  # not numeric: the columns the kind needs are checked by name
        return cols, meta, "parquet"
    header = read_header(path)
    numeric = [h for h in header if h]
    return LazyColumns(path, numeric, read_table), {}, "csv"


class LazyColumns(dict):
    """A CSV's columns, read (and checked: every value a finite number) only for the names asked:
    :meth:`load` reads a batch of them in one pass over the file."""

    def __init__(self, path, header, read_table):
        super().__init__({h: None for h in header})
        self._path, self._read = path, read_table

    def load(self, names) -> None:
        missing = [c for c in names if dict.__getitem__(self, c) is None]
        if missing:
            self.update(self._read(self._path, missing))

    def __getitem__(self, key):
        self.load([key])
        return super().__getitem__(key)


def read_yaml(path):
    """A YAML file's document.

    Args:
        path: The YAML file.

    Returns:
        The document (``None`` if the file is empty).

    Raises:
        ConfigError: The file cannot be read, is not UTF-8 or is not YAML (the file and the line named).
    """
    import yaml

    path = Path(path)
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:  # (worded as every command's missing file: io._open_text)
        raise ConfigError(path, "cannot open", None, exc.strerror or str(exc)) from None
    except UnicodeDecodeError:
        raise ConfigError(path, "file", None, "not UTF-8 text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise ConfigError(path, "yaml" if mark is None else f"line {mark.line + 1}", None, "not valid YAML") from None


def writable(path) -> Path:
    """Check that a file can be written, before the work that would fill it, so that nothing is lost.

    Its folder is made if missing.

    Args:
        path: The file.

    Returns:
        ``path`` as a ``Path``.

    Raises:
        OutputFileError: It is a directory, its folder cannot be made, or it cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputFileError(path, "is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFileError(path, f"cannot make its folder: {exc.strerror}") from None
    existed = path.exists()
    try:  # the only sure test (permissions, read-only or special file systems): open it
        with path.open("a"):
            pass
    except OSError as exc:
        raise OutputFileError(path, f"not writable: {exc.strerror}") from None
    if not existed:
        path.unlink()
    return path


def write_table(path, columns: Sequence[str], data: np.ndarray, fmt: str = "%.12g") -> None:
    """Write a table as CSV with a header row, or as Parquet when the path ends in ``.parquet``.

    Args:
        path: The file (any case of the suffix).
        columns: The column names.
        data: ``(rows, len(columns))`` values.
        fmt: The CSV's number format.

    Raises:
        ShapeError: ``data`` does not have one column a name.
        NonFiniteInputError: A value is not finite (its column and row named).
        OutputFileError: The file cannot be written.
    """
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != len(columns):
        raise ShapeError("data", data.shape, f"(N, {len(columns)})")
    if not np.isfinite(data).all():
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise NonFiniteInputError(f"{columns[c]} (row {r}) of the table for {path}", int(r), float(data[r, c]))
    _write(path, columns, data, fmt)


def _write(path, columns, data, fmt: str, meta: dict | None = None) -> Path:
    """``data`` as CSV with a header row, or as Parquet (``meta`` as JSON under ``rss_pin`` in its
    schema's metadata) when the path ends in ``.parquet``: :func:`write_table`'s and :func:`save_log`'s."""
    path = writable(path)
    try:
        if path.suffix.lower() == ".parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.table({c: data[:, k] for k, c in enumerate(columns)})
            if meta is not None:
                import json

                table = table.replace_schema_metadata({"rss_pin": json.dumps(meta)})
            pq.write_table(table, path)
        else:
            np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt=fmt)
    except OSError as exc:
        raise OutputFileError(path, exc.strerror or str(exc)) from None
    return path


def save_log(path, columns: Sequence[str], data: np.ndarray, meta: dict, fmt: str = "%.10g") -> Path:
    """Save a run's log: CSV with a header row, or Parquet with ``meta`` in its schema's metadata.

    Unlike :func:`write_table`, a log may hold NaN: a value that was not measured on that tick.

    Args:
        path: The file; Parquet when it ends in ``.parquet`` (any case).
        columns: The column names.
        data: ``(ticks, len(columns))`` values.
        meta: What the Parquet file keeps beside the table, as JSON under ``rss_pin``.
        fmt: The CSV's number format.

    Returns:
        The path written.

    Raises:
        OutputFileError: The file cannot be written.
    """
    return _write(path, columns, data, fmt, meta)


TABLE_SUFFIXES = (".csv", ".parquet")


def table_path(path, flag: str = "--out") -> Path:
    """``path`` if it names a table rss_pin writes (``.csv`` or ``.parquet``, any case).

    Args:
        path: The file asked for.
        flag: The option it was given to, for the error.

    Returns:
        ``path`` as a ``Path``.

    Raises:
        InputFileError: Its suffix is neither.
    """
    path = Path(path)
    if path.suffix.lower() not in TABLE_SUFFIXES:
        raise InputFileError(flag, None, None, f"{str(path)!r} must end in .csv or .parquet, not "
                                               f"{path.suffix or 'no suffix'!r}")
    return path


LOG_COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


def read_sensor_log(path, quaternion_tolerance: float = 1e-3):
    """Read a sensor log (CSV, or Parquet by suffix) with the columns :data:`LOG_COLUMNS`.

    Args:
        path: The file.
        quaternion_tolerance: How far a quaternion's norm may be off 1.

    Returns:
        The :class:`~rss_pin.zerog.synthetic.SensorLog`.

    Raises:
        InputFileError: A missing column, a value that is not a finite number, time not increasing,
            or a quaternion off unit norm (the line, header = line 1, and the column named).
    """
    from .zerog.synthetic import SensorLog

    path = Path(path)
    if path.suffix.lower() == ".parquet":
        cols = _read_parquet_columns(path, LOG_COLUMNS)

        def at(k):  # a Parquet file has rows (0 the first), not lines
            return None, f"row {k}: "
    else:
        cols, lines = read_table(path, LOG_COLUMNS, lines=True)

        def at(k):
            return int(lines[k]), ""
    t = cols["t"]
    if len(t) < 2:
        line, row = at(len(t) - 1)
        raise InputFileError(path, line, "t", f"{row}a log needs at least 2 samples, this one has {len(t)}")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = int(back[0])
        line, row = at(k + 1)
        raise InputFileError(path, line, "t", f"{row}time does not increase ({float(t[k])!r} then {float(t[k + 1])!r})")
    q = np.column_stack([cols[c] for c in ("qw", "qx", "qy", "qz")])
    norm = np.linalg.norm(q, axis=1)
    off = np.flatnonzero(np.abs(norm - 1.0) > quaternion_tolerance)
    if off.size:
        k = int(off[0])
        line, row = at(k)
        raise InputFileError(path, line, "qw", f"{row}quaternion norm {norm[k]:.6g} is not 1")
    return SensorLog(t, np.column_stack([cols[c] for c in ("x", "y", "z")]), q / norm[:, None],
                     np.column_stack([cols[c] for c in ("fx", "fy", "fz", "tx", "ty", "tz")]))


def _read_parquet_columns(path: Path, names) -> dict[str, np.ndarray]:
    """Numeric columns of a Parquet file as float arrays; a time column stored as a timestamp or
    a duration is turned into seconds (from the first sample, for a timestamp). Booleans, text and
    other types, a missing column, no rows, NaN: :class:`InputFileError` naming the column (and the
    row: 0 is the first)."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:
        raise InputFileError(path, None, None, f"cannot read Parquet: {exc}") from None
    missing = [c for c in names if c not in table.column_names]
    if missing:
        raise InputFileError(path, None, missing[0], f"missing column (the file has {', '.join(table.column_names)})")
    if table.num_rows == 0:
        raise InputFileError(path, None, None, "no rows")
    cols = {}
    for c in names:
        col = table.column(c)
        typ = col.type
        if pa.types.is_timestamp(typ):
            ns = pc.cast(col, pa.timestamp("ns")).cast(pa.int64()).to_numpy(zero_copy_only=False)
            v = (ns - ns[0]) * 1e-9
        elif pa.types.is_duration(typ):
            v = pc.cast(col, pa.duration("ns")).cast(pa.int64()).to_numpy(zero_copy_only=False) * 1e-9
        elif pa.types.is_integer(typ) or pa.types.is_floating(typ):
            v = col.to_numpy(zero_copy_only=False).astype(float)
        else:
            raise InputFileError(path, None, c, f"column of type {typ}, expected numbers")
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise InputFileError(path, None, c, f"row {int(bad[0])}: {float(v[bad[0]])!r} is not a finite number")
        cols[c] = v
    return cols


def write_sensor_log(path, log) -> Path:
    """Write a sensor log as CSV, or Parquet by suffix.

    Args:
        path: The file.
        log: The :class:`~rss_pin.zerog.synthetic.SensorLog`.

    Returns:
        The path written.

    Raises:
        NonFiniteInputError: A value is not finite.
        OutputFileError: The file cannot be written.
    """
    path = Path(path)
    write_table(path, LOG_COLUMNS, np.column_stack([log.t, log.position, log.quaternion, log.wrench]), fmt="%.12g")
    return path


def saturated_samples(wrench: np.ndarray, force_limit: float, torque_limit: float) -> np.ndarray:
    """The samples in which a channel is at or past the sensor's range.

    Args:
        wrench: ``(N, 6)`` readings [N, N m].
        force_limit: The force channels' range [N].
        torque_limit: The torque channels' range [N m].

    Returns:
        ``(N,)`` booleans.
    """
    w = np.abs(np.asarray(wrench, float))
    return (w[:, :3] >= force_limit * (1 - 1e-9)).any(axis=1) | (w[:, 3:] >= torque_limit * (1 - 1e-9)).any(axis=1)
