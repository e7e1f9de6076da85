"""The rss-pin command line: describe, ik, fk, workspace."""

import json

import numpy as np
import pytest
from conftest import random_reachable

from rss_pin.cli import main
from rss_pin.io import read_table, write_table


def test_describe_json(capsys, platform):
    assert main(["describe", platform.name, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["name"] == platform.name
    assert out["aux"]["type"] == platform.aux.kind
    assert set(out["aux"]) >= {"type", "axis", "lower", "upper"}
    assert np.array(out["legs"]["base_anchors"]).shape == (6, 3)
    assert np.array(out["legs"]["top_anchors"]).shape == (6, 3)
    assert len(out["neutral_pose"]) == 6 and len(out["sensor"]["xyz"]) == 3
    np.testing.assert_allclose(out["neutral_pose"][:3], platform.neutral_position)


def test_ik_then_fk_round_trip(tmp_path, platform):
    _, _, off = random_reachable(platform, 30, seed=7)
    cols = ["x", "y", "z", "roll", "pitch", "yaw"]
    write_table(tmp_path / "poses.csv", cols, off)
    assert main(["ik", platform.name, "--poses", str(tmp_path / "poses.csv"), "--out", str(tmp_path / "legs.csv")]) == 0
    legs = read_table(tmp_path / "legs.csv", [f"l{i}" for i in range(1, 7)])
    assert len(legs["l1"]) == 30
    assert main(["fk", platform.name, "--legs", str(tmp_path / "legs.csv"), "--out", str(tmp_path / "back.csv")]) == 0
    back = read_table(tmp_path / "back.csv", cols)
    np.testing.assert_allclose(np.column_stack([back[c] for c in cols]), off, atol=1e-9)


def test_ik_unreachable_row_names_the_line(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("x,y,z,roll,pitch,yaw\n0,0,0,0,0,0\n0,0,1.5,0,0,0\n")
    assert main(["ik", "slide", "--poses", str(tmp_path / "p.csv"), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "line 3" in err and "leg" in err and "by" in err
    assert not (tmp_path / "o.csv").exists()


def test_ik_and_fk_name_the_file_line_past_blank_lines(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("x,y,z,roll,pitch,yaw\n\n0,0,0,0,0,0\n\n\n0,0,1.5,0,0,0\n")
    assert main(["ik", "slide", "--poses", str(tmp_path / "p.csv"), "--out", str(tmp_path / "o.csv")]) == 2
    assert "line 6" in capsys.readouterr().err
    (tmp_path / "l.csv").write_text("l1,l2,l3,l4,l5,l6\n\n2.6,2.6,2.6,2.6,2.6,2.6\n\n9,9,9,9,9,9\n")
    assert main(["fk", "slide", "--legs", str(tmp_path / "l.csv"), "--out", str(tmp_path / "o.csv")]) == 2
    assert "line 5" in capsys.readouterr().err


def test_ik_missing_column(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("x,y,z,roll,pitch\n0,0,0,0,0\n")
    assert main(["ik", "slide", "--poses", str(tmp_path / "p.csv"), "--out", str(tmp_path / "o.csv")]) == 2
    assert "column 'yaw'" in capsys.readouterr().err


def test_workspace_json(capsys, platform):
    assert main(["workspace", platform.name, "--pose", "0", "0.1", "-0.05", "0", "0", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["axis"] == ("x" if platform.aux.kind == "prismatic" else "yaw")
    lo, hi = out["exact"]
    alo, ahi = out["approx"]
    assert lo < 0 < hi and alo < 0 < ahi


@pytest.mark.parametrize("bad", ["nan", "inf"])
def test_workspace_non_finite_pose(capsys, bad):
    assert main(["workspace", "slide", "--pose", bad, "0", "0", "0", "0", "0"]) == 2
    assert "finite" in capsys.readouterr().err


def test_unknown_platform_lists_the_shipped_ones(capsys):
    assert main(["describe", "slyde"]) == 2
    err = capsys.readouterr().err
    assert "slyde" in err and "slide, rotary" in err and err.count("\n") == 1


def test_version(capsys):
    import rss_pin

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"rss-pin {rss_pin.__version__}"
    assert rss_pin.__version__ == "0.2.0"


@pytest.mark.parametrize("argv,flag", [
    (["simulate", "slide", "--duration", "0", "--out", "x.csv"], "--duration"),
    (["simulate", "slide", "--duration", "nan", "--out", "x.csv"], "--duration"),
    (["simulate", "slide", "--dt", "0", "--out", "x.csv"], "--dt"),
    (["synthetic-log", "--rate", "0", "--out", "l.csv"], "--rate"),
    (["synthetic-log", "--pushes", "-3", "--out", "l.csv"], "--pushes"),
    (["compensate", "l.csv", "--payload", "p.json", "--force-limit", "0", "--out", "e.csv"], "--force-limit"),
])
def test_nonsense_flags_exit_2_naming_the_flag(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"argument {flag}" in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_lab_config_prints_a_configuration_that_reads_back(tmp_path, capsys):
    from rss_pin.hardware.config import lab_config

    assert main(["lab", "config"]) == 0
    path = tmp_path / "lab.yaml"
    path.write_text(capsys.readouterr().out)
    assert lab_config(path) == lab_config()


def test_lab_commands_name_a_bad_configuration(tmp_path, capsys):
    bad = tmp_path / "lab.yaml"
    bad.write_text("rate: -5\n")
    for args in (["lab", "run", str(bad), "--log", str(tmp_path / "r.parquet")], ["lab", "emulate", str(bad)],
                 ["lab", "resume", str(bad)]):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"{bad}: rate: must be positive" in err, err
    assert not (tmp_path / "r.parquet").exists()


def _options():
    """Every (command, option) of the parser, sub-commands' included."""
    import argparse

    from rss_pin.cli import build_parser

    out = []

    def walk(parser, name):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub, p in a.choices.items():
                    walk(p, f"{name} {sub}".strip())
            elif a.option_strings and not isinstance(a, argparse._HelpAction | argparse._VersionAction):
                out.append((name, a, parser))
    walk(build_parser(), "")
    return out


def test_every_help_shows_each_option_s_default_and_unit():
    from rss_pin.cli import _finite, _positive

    missing = []
    for name, action, parser in _options():
        text = parser.formatter_class(parser.prog)._get_help_string(action)
        if action.default not in (None, False) and "default" not in text:
            missing.append((name, action.option_strings, "default", text))
        if action.type in (_positive, _finite) and "[" not in text:  # a number: its unit in brackets
            missing.append((name, action.option_strings, "unit", text))
    assert not missing


def test_simulate_help_says_what_each_scenario_does(capsys):
    from rss_pin.allocation.scenarios import SCENARIO_LINES, SCENARIOS

    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    assert set(SCENARIO_LINES) == set(SCENARIOS) | {"file"}
    for k, line in SCENARIO_LINES.items():
        assert f"  {k:<19} {line}" in out
    assert "(default: impulse)" in out and "(default: workspace)" in out


def test_ik_and_fk_take_one_pose_and_print_it(capsys, platform):
    off = [0.05, -0.02, 0.03, 0.02, -0.04, 0.06]
    assert main(["ik", platform.name, "--pose", *map(str, off)]) == 0
    lines = capsys.readouterr().out.split()
    assert lines[0] == "l1,l2,l3,l4,l5,l6"
    legs = lines[1].split(",")
    assert main(["fk", platform.name, "--legs", *legs]) == 0
    out = capsys.readouterr().out.split()
    assert out[0] == "x,y,z,roll,pitch,yaw"
    np.testing.assert_allclose([float(x) for x in out[1].split(",")], off, atol=1e-9)


@pytest.mark.parametrize("argv, where", [
    (["ik", "slide", "--pose", "0", "0", "0", "0", "10", "0"], "--pose, column 'pitch': is 10 rad"),
    (["workspace", "slide", "--pose", "0", "0", "0", "0", "0", "-45"], "--pose, column 'yaw': is -45 rad"),
])
def test_an_angle_past_two_pi_asks_whether_it_is_in_degrees(argv, where, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert where in err and "is it in degrees?" in err and err.count("\n") == 1


def test_an_angle_in_degrees_in_a_file_names_its_line(tmp_path, capsys):
    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z,roll,pitch,yaw\n0,0,0,0,0,0\n0,0,0,30,0,0\n")
    assert main(["ik", "slide", "--poses", str(poses), "--out", str(tmp_path / "l.csv")]) == 2
    err = capsys.readouterr().err
    assert f"{poses}, line 3, column 'roll': is 30 rad, beyond 2 pi: is it in degrees?" in err
    assert not (tmp_path / "l.csv").exists()


def test_out_is_a_csv_or_a_parquet_table(tmp_path, capsys):
    import pyarrow.parquet as pq

    pose = ["--pose", "0", "0", "0", "0", "0", "0"]
    assert main(["ik", "slide", *pose, "--out", str(tmp_path / "l.txt")]) == 2
    assert "must end in .csv or .parquet, not '.txt'" in capsys.readouterr().err
    assert not (tmp_path / "l.txt").exists()
    assert main(["ik", "slide", *pose, "--out", str(tmp_path / "l.PARQUET")]) == 0
    table = pq.read_table(tmp_path / "l.PARQUET")
    assert table.column_names == [f"l{i}" for i in range(1, 7)]
    assert main(["ik", "slide", *pose, "--out", str(tmp_path / "l.csv")]) == 0
    np.testing.assert_allclose(read_table(tmp_path / "l.csv", ["l1"])["l1"], table.column("l1").to_numpy())


def test_a_missing_file_reads_the_same_in_every_command(tmp_path, capsys):
    gone = str(tmp_path / "gone")
    for argv in (["ik", "slide", "--poses", gone + ".csv"], ["fk", "slide", "--legs", gone + ".csv"],
                 ["dock", gone + ".yaml", "--out", str(tmp_path / "x.csv")], ["identify", gone + ".csv", "--json",
                                                                              str(tmp_path / "x.json")],
                 ["sweep", gone + ".yaml", "--out", str(tmp_path / "x.parquet")],
                 ["lab", "run", gone + ".yaml", "--log", str(tmp_path / "l")], ["view", gone + ".csv"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert ": cannot open: No such file or directory" in err and gone in err and err.count("\n") == 1, err


def test_a_closed_pipe_ends_the_command_quietly(tmp_path):
    import subprocess
    import sys

    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z,roll,pitch,yaw\n" + "0,0,0,0,0,0\n" * 20000)
    cmd = f"{sys.executable} -m rss_pin.cli ik slide --poses {poses} | head -2"
    out = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stderr == "", out.stderr
    assert out.stdout.splitlines()[0] == "l1,l2,l3,l4,l5,l6"


def test_json_summaries_say_their_units(tmp_path, capsys):
    from rss_pin.units import DOCK, IDENTIFY, LAB

    def numbers(d):
        return {k for k, v in d.items() if isinstance(v, int | float | list) and not isinstance(v, bool)}

    assert main(["simulate", "rotary", "--duration", "0.3", "--out", str(tmp_path / "s.csv")]) == 0
    s = json.loads(capsys.readouterr().out)
    assert numbers(s) <= set(s["units"]) and s["units"]["final_aux"] == "rad"
    assert main(["synthetic-log", "--duration", "6", "--out", str(tmp_path / "l.csv")]) == 0
    assert main(["identify", str(tmp_path / "l.csv"), "--json", str(tmp_path / "i.json")]) == 0
    i = json.loads((tmp_path / "i.json").read_text())
    assert numbers(i) <= set(i["units"]) and i["units"]["mass"] == "kg"
    cfg = tmp_path / "d.yaml"
    cfg.write_text("duration: 2.5\n")
    assert main(["dock", str(cfg), "--out", str(tmp_path / "d.csv"), "--json", str(tmp_path / "d.json")]) == 0
    d = json.loads((tmp_path / "d.json").read_text())
    assert numbers(d) <= set(d["units"]) | {"calibration", "response"}, numbers(d) - set(d["units"])
    assert d["units"]["peak_force"] == "N" and d["units"]["momentum_before"] == "kg m/s"
    assert set(DOCK) & set(IDENTIFY) == set() and "rate" in LAB
