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
