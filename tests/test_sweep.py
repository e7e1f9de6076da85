"""Sweeps: the file's forms and its errors, Dask against the serial loop row for row, a worker
killed mid-sweep, an interrupted sweep resumed, the CLI and its figures."""

import os
import signal

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import assert_rows_close

from rss_pin.cli import main
from rss_pin.errors import ConfigError
from rss_pin.sweep import load_sweep, run_sweep

# allocation runs of ~0.1-0.5 s: fast enough for many points
FAST = {"job": "compare", "base": {"scenario": "impulse", "duration": 0.4},
        "grid": {"params.kp": [300.0, 1000.0, 3000.0], "strategy": ["workspace", "workspace-approx"]}}


def _rows(path):
    rows = pq.read_table(path).to_pylist()
    for r in rows:
        r.pop("seconds")  # the wall time is the one column that differs between runs
    return rows


def _same(a, b):
    """Row for row, numbers to 1e-9 (tests/test_compare.py says why not bit for bit)."""
    assert_rows_close(a, b, rel=1e-9, abs_tol=1e-12)


def test_axis_forms_and_points():
    s = load_sweep({"job": "dock", "base": {"duration": 1.0},
                    "grid": {"delay": {"range": [0.0, 0.008, 0.004]}, "contact.stiffness": {"logspace": [4, 6, 3]},
                             "contact.damping": {"linspace": [100, 300, 3]}, "compensation": ["none", "model"]}})
    assert s.grid[0].values == pytest.approx([0.0, 0.004, 0.008])  # stop included: the steps land on it
    assert s.grid[1].values == pytest.approx([1e4, 1e5, 1e6])
    assert s.grid[2].values == pytest.approx([100.0, 200.0, 300.0])
    points = s.points()
    assert len(points) == 3 * 3 * 3 * 2 and len({tuple(sorted(p.items())) for p in points}) == len(points)


def test_random_samples_are_reproducible_and_within_their_axes():
    doc = {"job": "identify", "base": {"duration": 10.0}, "grid": {"method": ["joint", "consistent"]},
           "random": {"samples": 5, "seed": 3,
                      "axes": {"force_noise": {"logspace": [-2, 0, 2]}, "seed": [1, 2, 3],
                               "torque_noise": {"range": [0.0, 0.1, 0.05]}}}}
    a, b = load_sweep(doc).points(), load_sweep(doc).points()
    assert a == b and len(a) == 10
    assert all(0.01 <= p["force_noise"] <= 1.0 and p["seed"] in (1, 2, 3) and 0 <= p["torque_noise"] <= 0.1 for p in a)
    assert len({p["force_noise"] for p in a}) == 10


@pytest.mark.parametrize("doc, key", [
    ({"job": "fly", "grid": {}}, "job"),
    ({"job": "dock", "grid": {"delay": []}}, "grid.delay"),
    ({"job": "dock", "grid": {"contact.stiffnes": [1e5]}}, "contact.stiffnes"),
    ({"job": "dock", "grid": {"delay": ["soon"]}}, "delay"),
    ({"job": "dock", "grid": {"delay": {"logspace": [1, 2]}}}, "grid.delay"),
    ({"job": "dock", "grid": {"delay": {"range": [0, 1, -0.1]}}}, "grid.delay"),
    ({"job": "dock", "grid": {"delay": [{"a": 1}]}}, "grid.delay"),
    ({"job": "dock", "gird": {}}, "gird"),
    ({"job": "compare", "grid": {"params.kq": [1.0]}}, "params.kq"),
    ({"job": "compare", "grid": {"strategy": ["best"]}}, "strategy"),
    ({"job": "identify", "grid": {"duration": [1.0]}}, "duration"),
    ({"job": "identify", "random": {"samples": 3, "axes": {"seed": []}}}, "grid.seed"),
    ({"job": "identify", "random": {"samples": 0, "axes": {"seed": [1]}}}, "random.samples"),
])
def test_a_bad_sweep_is_named_before_any_task_runs(tmp_path, doc, key):
    with pytest.raises(ConfigError) as err:
        run_sweep(doc, tmp_path / "r.parquet", workers=0)
    assert err.value.key == key
    assert not (tmp_path / "r.parquet").exists()


def test_dask_with_two_workers_equals_the_serial_loop_row_for_row(tmp_path):
    serial = run_sweep(FAST, tmp_path / "serial.parquet", workers=0)
    dask = run_sweep(FAST, tmp_path / "dask.parquet", workers=2)
    assert serial["computed"] == dask["computed"] == 6
    a, b = _rows(tmp_path / "serial.parquet"), _rows(tmp_path / "dask.parquet")
    _same(a, b)
    assert [(r["params.kp"], r["strategy"]) for r in a] == [(kp, s) for kp in (300.0, 1000.0, 3000.0)
                                                            for s in ("workspace", "workspace-approx")]
    assert all(r["error"] is None and np.isfinite(r["max_abs_e"]) for r in a)
    # a stiffer gain moves the legs further: the rows are the runs, not copies of one
    margins = [r["min_leg_margin"] for r in a if r["strategy"] == "workspace"]
    assert margins == sorted(margins, reverse=True) and len(set(margins)) == 3


def test_a_worker_killed_mid_sweep_loses_no_row_and_keeps_none_twice(tmp_path):
    from distributed import Client, LocalCluster

    doc = {**FAST, "base": {"scenario": "impulse", "duration": 1.0},
           "grid": {"params.kp": [200.0, 400.0, 800.0, 1600.0, 3200.0, 6400.0]}}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        with Client(cluster) as client:  # closed before the sweep's own: two clients in one process
            pids = list(client.run(os.getpid).values())  # raced on one asyncio event (1 run in 5)
        killed = []

        def kill_one(row):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)  # a worker dies with its running task
                killed.append(row)

        stats = run_sweep(doc, tmp_path / "r.parquet", scheduler=cluster.scheduler_address, on_result=kill_one)
    assert killed and stats["computed"] == 6
    rows = _rows(tmp_path / "r.parquet")
    assert sorted(r["params.kp"] for r in rows) == [200.0, 400.0, 800.0, 1600.0, 3200.0, 6400.0]
    assert len({r["key"] for r in rows}) == 6
    assert all(r["error"] is None and r["min_leg_margin"] > 0 for r in rows)
    margins = [r["min_leg_margin"] for r in rows]  # the rows are the runs of their gains, in order
    assert margins == sorted(margins, reverse=True)


def test_an_interrupted_sweep_keeps_its_rows_and_a_rerun_computes_only_the_rest(tmp_path):
    out = tmp_path / "r.parquet"
    seen = []

    def interrupt(row):
        seen.append(row)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(FAST, out, workers=0, on_result=interrupt)
    assert len(_rows(out)) == 2  # written on the way out
    again = run_sweep(FAST, out, workers=0)
    assert again == {"points": 6, "computed": 4, "found": 2, "failed": 0, "first_error": None, "out": str(out)}
    assert run_sweep(FAST, out, workers=2)["computed"] == 0  # nothing left, not even a cluster's worth
    full = run_sweep(FAST, tmp_path / "full.parquet", workers=0)
    assert full["computed"] == 6
    _same(_rows(out), _rows(tmp_path / "full.parquet"))


def test_a_torn_journal_line_is_ignored_and_that_point_computed_again(tmp_path):
    out = tmp_path / "r.parquet"
    run_sweep(FAST, out, workers=0)
    journal = tmp_path / "r.parquet.journal"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])
    out.unlink()
    assert run_sweep(FAST, out, workers=0)["computed"] == 1


def test_a_point_the_library_refuses_is_a_row_with_its_error(tmp_path):
    doc = {"job": "compare", "base": {"scenario": "impulse", "dt": 0.05}, "grid": {"duration": [0.2, 0.01]}}
    run_sweep(doc, tmp_path / "r.parquet", workers=0)
    rows = _rows(tmp_path / "r.parquet")
    assert rows[0]["error"] is None and rows[0]["max_abs_e"] > 0
    assert "dt is 0.05, outside (0, 0.01]" in rows[1]["error"] and rows[1]["max_abs_e"] is None


def test_cli_sweep_writes_results_and_figures(tmp_path, capsys):
    import yaml

    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({**FAST, "grid": {**FAST["grid"], "params.kp": [300.0, 3000.0],
                                                      "speed_margin": [0.5, 0.98]}}))
    out = tmp_path / "r.parquet"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    said = capsys.readouterr().out
    assert "8 points: 8 computed, 0 found already done" in said
    figures = tmp_path / "r_figures"
    maps = sorted(p.name for p in figures.glob("*.png"))
    assert maps == ["settling_time_speed_margin_over_params_kp.png"]
    best = (figures / "best.md").read_text()
    assert best.count("\n| ") == 9  # header + 8 points
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    assert "8 points: 0 computed, 8 found already done" in capsys.readouterr().out
    sweep.write_text("job: dock\ngrid: {delay: []}\n")
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0"]) == 2
    assert "grid.delay" in capsys.readouterr().err


def test_identify_and_dock_jobs_give_their_figures(tmp_path):
    doc = {"job": "identify", "base": {"duration": 20.0}, "grid": {"method": ["joint", "consistent"]}}
    run_sweep(doc, tmp_path / "id.parquet", workers=0)
    rows = _rows(tmp_path / "id.parquet")
    assert [r["method"] for r in rows] == ["joint", "consistent"]
    assert all(r["error"] is None and r["mass_error"] < 1e-3 and r["com_error"] < 1e-3 for r in rows)
    dock = {"job": "dock", "base": {"duration": 1.2, "contact": {"gap": 0.02}}, "grid": {"compensation": ["model"]}}
    run_sweep(dock, tmp_path / "dock.parquet", workers=0)
    (row,) = _rows(tmp_path / "dock.parquet")
    assert row["abs_restitution_error"] < 0.01
    assert row["restitution_error"] == pytest.approx(row["restitution"] - row["restitution_ideal"], abs=1e-15)


def test_a_docking_sweep_over_methods_tables_each_method_s_error_in_each_case(tmp_path):
    from rss_pin.sweep.maps import method_table

    sweep = load_sweep({"job": "dock", "grid": {"compensation": ["model", "none"], "delay": [0.0, 0.004]}})
    rows = [{"compensation": m, "delay": d, "restitution_ideal": 0.85, "restitution_error": err}
            for (m, d), err in {("model", 0.0): 1e-5, ("none", 0.0): 0.046, ("model", 0.004): -2e-5,
                                ("none", 0.004): None}.items()]
    text = method_table(rows, sweep, tmp_path / "methods.md").read_text().splitlines()
    assert text[0] == "# Restitution error, e - e_ideal, by method (2 cases)"
    assert text[2] == "| delay | ideal | model | none |"
    assert text[4:] == ["| 0.0 | 0.8500 | +0.0000 | +0.0460 |", "| 0.004 | 0.8500 | -0.0000 | - |"]


def test_a_sweep_with_failed_points_exits_non_zero_and_a_rerun_retries_them(tmp_path, capsys):
    """The controller beside the sweep file raises until a flag file exists: every point is an error
    row, the sweep exits 5 naming the first one's cause; the rerun computes them again."""
    import yaml

    (tmp_path / "armed.py").write_text(
        "import os\n\nimport numpy as np\n\n\ndef make(flag):\n    def control(t, chaser, target):\n"
        "        if not os.path.exists(flag):\n            raise RuntimeError('not armed')\n"
        "        return np.zeros(6), np.zeros(6)\n    return control\n")
    flag = tmp_path / "flag"
    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({"job": "dock", "base": {"duration": 0.3, "controller": "armed:make",
                                                             "controller_args": {"flag": str(flag)}},
                                     "grid": {"delay": [0.0, 0.004]}}))
    out = tmp_path / "r.parquet"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 5
    err = capsys.readouterr().err
    assert "2 of 2 points failed (a rerun retries them); the first: the controller armed:make at tick 0" in err
    assert "raised RuntimeError: not armed" in err
    flag.touch()
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    assert "2 points: 2 computed, 0 found already done" in capsys.readouterr().out
    assert [r["error"] for r in pq.read_table(out).to_pylist()] == [None, None]


def test_a_study_of_your_own_vector_elements_several_figures_and_units(tmp_path):
    """An axis on a vector's element, two figures of merit, a heat map each with the units on its
    axes and its colour bar; a figure or an index that is not there is refused before any point."""
    import matplotlib.image

    from rss_pin.sweep import sweep_maps

    doc = {"job": "compare", "base": {"scenario": "impulse", "duration": 0.3, "params": {}},
           "grid": {"params.kp": [300.0, 3000.0], "speed_margin": [0.5, 0.98]},
           "figures": ["max_abs_e", "settling_time"]}
    sweep = load_sweep(doc)
    out = tmp_path / "r.parquet"
    run_sweep(sweep, out, workers=0)
    files = sweep_maps(pq.read_table(out).to_pylist(), sweep, tmp_path / "maps")
    names = sorted(p.name for p in files if p.suffix == ".png")
    assert names == ["max_abs_e_speed_margin_over_params_kp.png", "settling_time_speed_margin_over_params_kp.png"]
    assert matplotlib.image.imread(files[0]).shape[0] > 100
    from rss_pin.sweep.jobs import JOBS
    from rss_pin.units import label

    assert label("settling_time", JOBS["compare"].units) == "settling_time [s]"
    assert label("chaser.velocity[0]", JOBS["dock"].units) == "chaser.velocity[0] [m/s]"
    assert label("chaser.velocity[4]", JOBS["dock"].units) == "chaser.velocity[4] [rad/s]"
    assert label("contact.stiffness", JOBS["dock"].units) == "contact.stiffness [N/m]"
    # a vector's element is an axis of its own, its column named by it
    dock = load_sweep({"job": "dock", "base": {"duration": 0.5}, "grid": {"chaser.velocity[0]": [0.02, 0.05]}})
    from rss_pin.sweep.jobs import with_point

    c = with_point(dock.base, dock.points()[0], JOBS["dock"].defaults)
    assert c["chaser"]["velocity"] == [0.02, 0, 0, 0, 0, 0]
    for bad, where, why in (({"figures": ["peak"]}, "figures[0]", "not a figure of compare; one of reach"),
                            ({"grid": {"params.kp": [1.0], "platform[0]": [1.0]}}, "platform[0]",
                             "platform is not a vector")):
        with pytest.raises(ConfigError, match=why) as err:
            load_sweep({**doc, **bad})
        assert err.value.key == where
    with pytest.raises(ConfigError, match="index 6 is past the end of velocity, of length 6"):
        load_sweep({"job": "dock", "base": {}, "grid": {"chaser.velocity[6]": [0.01]}})
    with pytest.warns(UserWarning, match="a vector axis is not numeric; sweep its elements instead"):
        vec = load_sweep({"job": "compare", "base": {"duration": 0.3}, "grid": {"speed_margin": [0.5, 0.98]}})
        vec.grid[0].values = [[0.5, 0.5], [0.9, 0.9]]
        sweep_maps([], vec, tmp_path / "vec")
