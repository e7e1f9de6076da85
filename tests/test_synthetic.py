"""Synthetic logs: bad arguments are refused, naming the field."""

import pytest

from rss_pin import load_platform
from rss_pin.errors import OutOfRangeError
from rss_pin.zerog.synthetic import dynamic_program, make_log, ur20_payload


@pytest.mark.parametrize("program_kw,log_kw,field", [
    ({"duration": 0.0}, {}, "duration"),
    ({"duration": 10.0}, {"rate": 0.0}, "rate"),
    ({"duration": 10.0}, {"pushes": -3}, "pushes"),
    ({"duration": 3.0}, {"pushes": 2}, "duration (with pushes)"),
])
def test_bad_arguments_are_named(program_kw, log_kw, field):
    P = load_platform("slide")
    with pytest.raises(OutOfRangeError) as err:
        make_log(P, ur20_payload(P), dynamic_program(P, **program_kw), **log_kw)
    assert err.value.field == field
