"""Run logs: columns, files, metrics, the CLI's simulate."""

import json

import numpy as np
import pytest

from rss_pin.allocation.sim import COLUMNS, run
from rss_pin.cli import main
from rss_pin.io import read_table

REQUIRED = (["t", "aux"] + [f"plat_{c}" for c in ("x", "y", "z", "roll", "pitch", "yaw")]
            + [f"ee_{c}" for c in ("x", "y", "z", "roll", "pitch", "yaw")] + [f"l{i}" for i in range(1, 7)]
            + ["e", "ws_plat", "ws_aux", "saturated"])


def test_log_has_the_required_columns_and_consistent_rows(slide):
    log = run(slide, "const-velocity", "workspace", dt=4e-3, duration=2.0)
    assert set(REQUIRED) <= set(COLUMNS)
    assert log.data.shape == (501, len(COLUMNS)) and np.isfinite(log.data).all()
    # ee_x = aux + hexapod x on the slide (carriage axes aligned with the world)
    np.testing.assert_allclose(log.column("ee_x"), log.column("aux") + log.column("plat_x"), atol=1e-12)
    np.testing.assert_allclose(np.diff(log.column("ee_x")) / 4e-3, 0.2, atol=1e-9)


def test_csv_and_parquet_round_trip(tmp_path, rotary):
    log = run(rotary, "impulse", "barrier-cost", dt=4e-3, duration=1.0)
    t = read_table(log.save(tmp_path / "run.csv"), REQUIRED)
    np.testing.assert_allclose(t["aux"], log.column("aux"), rtol=1e-9)
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(log.save(tmp_path / "run.parquet"))
    np.testing.assert_array_equal(table.column("l3").to_numpy(), log.column("l3"))
    assert json.loads(table.schema.metadata[b"rss_pin"])["strategy"] == "barrier-cost"


def test_simulate_cli(tmp_path, capsys):
    out = tmp_path / "log.csv"
    assert main(["simulate", "slide", "--scenario", "impulse", "--strategy", "workspace", "--duration", "1",
                 "--dt", "0.004", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ticks"] == 251 and out.exists()


def test_simulate_cli_with_a_twist_file(tmp_path, capsys):
    tw = tmp_path / "tw.csv"
    tw.write_text("t,vx,vy,vz,wx,wy,wz\n0,0.1,0,0,0,0,0\n0.5,0,0,0,0,0,0\n")
    assert main(["simulate", "slide", "--twist-file", str(tw), "--strategy", "equal", "--dt", "0.01",
                 "--out", str(tmp_path / "o.csv")]) == 0
    t = read_table(tmp_path / "o.csv", ["ee_x"])
    assert t["ee_x"][-1] - t["ee_x"][0] == pytest.approx(0.05, abs=1e-9)


def test_simulate_cli_rejects_bad_file(tmp_path, capsys):
    tw = tmp_path / "tw.csv"
    tw.write_text("t,vx,vy,vz,wx,wy,wz\n0,nan,0,0,0,0,0\n")
    assert main(["simulate", "slide", "--twist-file", str(tw), "--out", str(tmp_path / "o.csv")]) == 2
    assert "line 2, column 'vx'" in capsys.readouterr().err


def test_rotary_yaw_is_continuous_through_pi(rotary):
    # the turntable carries the payload past +-pi: the log's yaw must not wrap
    log = run(rotary, "const-velocity", "workspace", dt=8e-3, check_fk=False)
    yaw = log.column("ee_yaw")
    assert yaw.max() - yaw.min() > 2 * np.pi
    assert np.abs(np.diff(yaw)).max() < 0.01


@pytest.mark.parametrize("kw,field", [({"duration": 0.0}, "duration"), ({"duration": -1.0}, "duration"),
                                      ({"duration": float("nan")}, "duration"), ({"dt": 0.0}, "dt"),
                                      ({"dt": 100.0}, "dt"), ({"dt": 1e-7, "duration": 10.0}, "duration / dt (ticks)")])
def test_run_refuses_nonsense_durations_and_ticks(rotary, kw, field):
    # a zero duration used to run the default one, dt = 100 zero ticks, dt = 1e-7 a MemoryError
    from rss_pin.errors import OutOfRangeError

    with pytest.raises(OutOfRangeError) as err:
        run(rotary, "impulse", "workspace", **{"dt": 4e-3, **kw})
    assert err.value.field == field
