"""CSV reading: errors name the file, the line and the column."""

import numpy as np
import pytest

from rss_pin import InputFileError
from rss_pin.io import read_table, write_table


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
    with pytest.raises(ValueError, match="column 'b'"):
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
