"""Scenario definitions: start states, commands, CSV files."""

import numpy as np
import pytest

from rss_pin import InputFileError
from rss_pin.allocation.scenarios import SCENARIOS, make_scenario


def test_every_scenario_is_defined_for_both_platforms(platform):
    for name in SCENARIOS:
        sc = make_scenario(name, platform)
        assert sc.duration > 0
        cmd = sc.command(0.5)
        assert cmd.shape == (6,) and np.isfinite(cmd).all()
        assert platform.aux.lower <= sc.aux0 <= platform.aux.upper


def test_impulse_starts_at_two_metres_on_the_slide(slide):
    sc = make_scenario("impulse", slide)
    assert sc.aux0 == pytest.approx(2.0) and not sc.command(3.0).any()


def test_const_velocity_moves_along_the_aux_axis(slide, rotary):
    assert make_scenario("const-velocity", slide).command(1.0)[0] > 0
    t = make_scenario("const-velocity", rotary).command(1.0)
    assert t[5] > 0 and not t[:5].any()


def test_twist_file_is_held_between_rows(tmp_path):
    path = tmp_path / "tw.csv"
    path.write_text("t,vx,vy,vz,wx,wy,wz\n0,0.1,0,0,0,0,0\n1.0,0,0.2,0,0,0,0\n")
    sc = make_scenario("file", None, path=path)
    assert sc.kind == "twist" and sc.duration == 1.0
    np.testing.assert_array_equal(sc.command(0.5), [0.1, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(sc.command(1.5), [0, 0.2, 0, 0, 0, 0])


def test_wrench_file(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("t,fx,fy,fz,tx,ty,tz\n0,5,0,0,0,0,1\n2,0,0,0,0,0,0\n")
    assert make_scenario("file", None, path=path).kind == "wrench"


def test_time_going_backwards_names_the_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n")
    with pytest.raises(InputFileError, match=r"line 4, column 't'"):
        make_scenario("file", None, path=path)


def test_unknown_columns_and_names(tmp_path, slide):
    path = tmp_path / "x.csv"
    path.write_text("t,a,b\n0,1,2\n")
    with pytest.raises(InputFileError, match="need columns"):
        make_scenario("file", None, path=path)
    with pytest.raises(ValueError, match="unknown scenario"):
        make_scenario("loop", slide)
