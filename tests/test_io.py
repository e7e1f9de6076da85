"""CSV reading: errors name the file, the line and the column."""

import numpy as np
import pytest

from rss_pin import InputFileError
from rss_pin.io import read_sensor_log, read_table, write_table


def _csv(tmp_path, text):
    path = tmp_path / "in.csv"
    path.write_text(text)
    return path


def test_round_trip(tmp_path):
    data = np.array([[1.0, -2.5], [3.25, 1e-9]])
    write_table(tmp_path / "t.csv", ["a", "b"], data)
    t = read_table(tmp_path / "t.csv", ["b", "a"])
    np.testing.assert_array_equal(t["a"], data[:, 0])
    np.testing.assert_array_equal(t["b"], data[:, 1])


def test_missing_column_is_named(tmp_path):
    with pytest.raises(InputFileError, match=r"line 1, column 'c': missing column") as exc:
        read_table(_csv(tmp_path, "a,b\n1,2\n"), ["a", "c"])
    assert exc.value.line == 1 and exc.value.column == "c"


def test_bad_value_names_line_and_column(tmp_path):
    with pytest.raises(InputFileError, match=r"line 3, column 'b': 'x' is not a number"):
        read_table(_csv(tmp_path, "a,b\n1,2\n3,x\n"), ["a", "b"])


def test_nan_value_is_refused(tmp_path):
    with pytest.raises(InputFileError, match=r"line 2, column 'a': 'nan' is not a finite number"):
        read_table(_csv(tmp_path, "a,b\nnan,2\n"), ["a", "b"])


def test_short_row_and_empty_file(tmp_path):
    with pytest.raises(InputFileError, match="line 2"):
        read_table(_csv(tmp_path, "a,b\n1\n"), ["a", "b"])
    with pytest.raises(InputFileError, match="empty file"):
        read_table(_csv(tmp_path, ""), ["a"])
    with pytest.raises(InputFileError, match="no data rows"):
        read_table(_csv(tmp_path, "a\n"), ["a"])


def test_writer_refuses_non_finite(tmp_path):
    with pytest.raises(ValueError, match=r"b \(row 0\).* is nan"):
        write_table(tmp_path / "o.csv", ["a", "b"], np.array([[1.0, np.nan]]))


def _log_csv(tmp_path, rows):
    head = "t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n"
    path = tmp_path / "log.csv"
    path.write_text(head + "\n".join(rows) + "\n")
    return path


def test_sensor_log_errors_name_the_line(tmp_path):
    from rss_pin.io import read_sensor_log

    good = "0,0,0,2,1,0,0,0,0,0,-780,0,0,0"
    with pytest.raises(InputFileError, match=r"line 3, column 'fx'"):
        read_sensor_log(_log_csv(tmp_path, [good, "0.004,0,0,2,1,0,0,0,nan,0,0,0,0,0"]))
    with pytest.raises(InputFileError, match=r"line 3, column 't': time does not increase"):
        read_sensor_log(_log_csv(tmp_path, [good, "0,0,0,2,1,0,0,0,0,0,0,0,0,0"]))
    with pytest.raises(InputFileError, match=r"line 3, column 'qw': quaternion norm 1.1"):
        read_sensor_log(_log_csv(tmp_path, [good, "0.004,0,0,2,1.1,0,0,0,0,0,0,0,0,0"]))
    (tmp_path / "short.csv").write_text("t,x,y,z\n0,0,0,0\n")
    with pytest.raises(InputFileError, match="column 'qw': missing"):
        read_sensor_log(tmp_path / "short.csv")


def test_saturation_is_flagged():
    from rss_pin.io import saturated_samples

    w = np.array([[0, 0, -100.0, 0, 0, 0], [0, 0, -2500.0, 0, 0, 0], [0, 0, 0, 0, 400.0, 0]])
    np.testing.assert_array_equal(saturated_samples(w, 2500.0, 400.0), [False, True, True])


def test_errors_pickle_across_processes():
    import pickle

    from rss_pin import ConvergenceError, ModelError, UnreachablePoseError

    for e in (UnreachablePoseError("leg 2 length", 3.5, 2.0, 3.45, "m"), InputFileError("a.csv", 3, "t", "bad"),
              ModelError("g.yaml", "hexapod.top_radius", "missing"), ConvergenceError("fk", 4, 1e-3, "singular")):
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e)


# -- bad input (issue 12, groups 4, 5, 7): files read loosely, file system errors, messages --

def _log_rows(n=6):
    rows = []
    for k in range(n):
        rows.append(f"{0.004 * k},0,0,2.9,1,0,0,0,0,0,-780,0,0,0")
    return rows


def test_line_numbers_count_blank_lines(tmp_path):
    rows = _log_rows()
    rows[4] = rows[3]  # time repeats on the 5th data row
    path = tmp_path / "log.csv"
    path.write_text("t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n\n" + "\n\n".join(rows) + "\n")
    with pytest.raises(InputFileError) as err:
        read_sensor_log(path)
    lines = path.read_text().splitlines()
    assert err.value.line is not None and lines[err.value.line - 1] == rows[4]
    assert "np.float64" not in str(err.value)


def test_bom_and_encoding(tmp_path):
    path = tmp_path / "log.csv"
    path.write_bytes(b"\xef\xbb\xbf" + ("t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n" + "\n".join(_log_rows())).encode())
    assert len(read_sensor_log(path).t) == 6  # Excel's byte-order mark is not part of the header
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(b"t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n" + b"0,\xe9,0\n")
    with pytest.raises(InputFileError) as err:
        read_sensor_log(bad)
    assert err.value.line == 2 and "UTF-8" in str(err.value)


def _parquet(path, **override):
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 6
    cols = {c: pa.array(np.zeros(n)) for c in ("x", "y", "z", "qx", "qy", "qz", "fx", "fy", "tx", "ty", "tz")}
    cols.update(t=pa.array(np.arange(n) * 0.004), qw=pa.array(np.ones(n)), fz=pa.array(np.full(n, -780.0)))
    cols.update(override)
    pq.write_table(pa.table(cols), path)
    return path


def test_parquet_columns_are_typed(tmp_path):
    import pyarrow as pa

    ns = (np.arange(6) * 4_000_000).astype("int64")  # 4 ms apart
    log = read_sensor_log(_parquet(tmp_path / "ts.PARQUET", t=pa.array(ns, pa.timestamp("ns"))))
    np.testing.assert_allclose(log.t, np.arange(6) * 0.004)  # seconds, not nanoseconds
    for bad, what in ((pa.array([True] * 6), "bool"), (pa.array(["a"] * 6), "string")):
        with pytest.raises(InputFileError) as err:
            read_sensor_log(_parquet(tmp_path / f"{what}.parquet", fx=bad))
        assert err.value.column == "fx" and what in str(err.value)
    with pytest.raises(InputFileError, match="no rows"):
        read_sensor_log(_parquet(tmp_path / "empty.parquet", **{c: pa.array([], pa.float64()) for c in
                                                                ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx",
                                                                 "fy", "fz", "tx", "ty", "tz")}))
    with pytest.raises(InputFileError) as err:
        read_sensor_log(_parquet(tmp_path / "nan.parquet", fz=pa.array([0, 0, np.nan, 0, 0, 0.0])))
    assert err.value.line is None and "row 2" in str(err.value)  # a Parquet file has rows, not lines


def test_outputs_are_checked_before_the_work(tmp_path, capsys):
    from rss_pin.cli import main
    from rss_pin.errors import OutputFileError
    from rss_pin.io import writable

    with pytest.raises(OutputFileError, match="directory"):
        writable(tmp_path)
    log = tmp_path / "log.csv"
    log.write_text("t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n" + "\n".join(_log_rows()) + "\n")
    assert main(["identify", str(log), "--json", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a directory" in err and "Traceback" not in err
    missing = str(tmp_path / "none.csv")
    assert main(["simulate", "slide", "--twist-file", missing, "--out", str(tmp_path / "r.csv")]) == 2
    assert "none.csv: cannot open" in capsys.readouterr().err


def test_cli_warnings_are_one_line(tmp_path):
    import subprocess
    import sys

    log = tmp_path / "log.csv"
    log.write_text("t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n" + "\n".join(_log_rows(40)) + "\n")
    payload = tmp_path / "p.json"  # a payload whose inertia was not identified: compensate warns
    payload.write_text('{"mass": 10.0, "com": [0, 0, 0.1], "inertia": null}')
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "compensate", str(log), "--payload", str(payload),
                          "--out", str(tmp_path / "e.csv")], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "rss-pin: warning:" in out.stderr and ".py:" not in out.stderr
