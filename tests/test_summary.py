"""The figures measured on a docking's log (rss_pin.simulator.summary)."""

import json
import math

import numpy as np
import pytest

from rss_pin.simulator.config import dock_config
from rss_pin.simulator.contact import pair_geometry
from rss_pin.simulator.lab import load_lab
from rss_pin.simulator.summary import COL, COLUMNS, DockLog, summarise

RATE = 250.0


def _log(n=200):
    """A log of two bodies at rest 0.1 m apart along the face, the chaser's sensed x force pushing
    it with 10 N over ticks 50-59 (the simulated bodies apart), and its thrust 30 N over 100-149."""
    config = dock_config({"rate": RATE})
    lab = load_lab()
    geo = pair_geometry(lab, np.zeros(3))
    data = np.zeros((n, len(COLUMNS)))
    data[:, COL["t"]] = np.arange(n) / RATE
    for s in ("chaser", "target"):
        data[:, COL[f"{s}_qw"]] = 1.0
    # the chaser's centre at the origin, the target's where its face is 0.1 m beyond the chaser's tip
    target = np.asarray(geo.tip) - np.asarray(geo.face) - 0.1 * np.asarray(geo.normal)
    for k, c in enumerate("xyz"):
        data[:, COL[f"target_{c}"]] = target[k]
    data[50:60, COL["chaser_fx"]] = 10.0  # sensed: a force of no contact the simulation had
    data[100:150, COL["chaser_fx"]] = 30.0  # thrust, and all of it
    data[100:150, COL["chaser_thrust_fx"]] = 30.0
    data[:, COL["contact_force"]] = np.nan  # (a lab run's log: no truth)
    data[:, COL["penetration"]] = np.nan
    return DockLog(data, config), config, geo, lab


def test_impulse_apart_leaves_out_what_is_not_the_sensors():
    log, config, geo, lab = _log()
    s = summarise(log, 500.0, 800.0, config, geo=geo)
    # the only impulse from the sensors is the 10 N over 10 ticks, all while the bodies were apart
    assert s["impulse_apart"] == pytest.approx(1.0)
    log.data[50:60, COL["chaser_fx"]] = 0.0
    assert summarise(log, 500.0, 800.0, config, geo=geo)["impulse_apart"] == 0.0  # the thrust is none of it


def test_contact_duration_is_the_contact_the_spacecraft_received_and_no_figure_is_nan():
    log, config, geo, lab = _log()
    log.data[20:171, COL["applied_contact"]] = 5.0  # 151 ticks of contact received, no truth logged
    s = summarise(log, 500.0, 800.0, config, geo=geo, lab=lab)
    assert s["contact_duration"] == pytest.approx(151 / RATE)
    assert s["peak_force"] is None  # (no truth: no value, not NaN)
    text = json.dumps(s, allow_nan=False)  # JSON has no NaN: a figure with no value is null

    def walk(x):
        if isinstance(x, dict):
            return all(walk(v) for v in x.values())
        if isinstance(x, list | tuple):
            return all(walk(v) for v in x)
        return not (isinstance(x, float) and not math.isfinite(x))

    assert walk(json.loads(text))


def test_a_dock_log_as_a_table_is_its_columns():
    data = np.arange(3 * len(COLUMNS), dtype=float).reshape(3, len(COLUMNS))
    frame = DockLog(data, {}).to_pandas()
    assert list(frame.columns) == list(COLUMNS)
    np.testing.assert_array_equal(frame["chaser_vx"].to_numpy(), data[:, COLUMNS.index("chaser_vx")])
