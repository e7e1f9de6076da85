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
    assert rss_pin.__version__ == "0.1.0"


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
