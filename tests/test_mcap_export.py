"""A run's log as MCAP: read back with the ROS 2 decoder, every message is the log's row."""

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from rss_pin.cli import main
from rss_pin.errors import InputFileError
from rss_pin.mcap_export import export_mcap
from rss_pin.simulator.loop import dock


def _messages(path) -> dict:
    out = {}
    with open(path, "rb") as f:
        for schema, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages():
            out.setdefault(channel.topic, []).append((schema.name, message.log_time, msg))
    return out


@pytest.fixture(scope="module")
def docked(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dock")
    log = dock({"duration": 1.0, "contact": {"gap": 0.01}, "controller": "approach",
                "controller_args": {"speed": 0.03}}, path=folder / "d.parquet")
    log.save(folder / "d.csv")
    return log, folder


@pytest.mark.parametrize("suffix,tol", [(".parquet", 1e-12), (".csv", 1e-9)])  # (the CSV's 10 digits)
def test_a_docking_s_log_round_trips_through_the_ros2_decoder(docked, suffix, tol, tmp_path):
    log, folder = docked
    out = export_mcap(folder / f"d{suffix}", tmp_path / "d.mcap")
    m = _messages(tmp_path / "d.mcap")
    n = len(log.data)
    assert out["ticks"] == n and all(len(m[k]) == n for k in out["topics"])
    t = log.column("t")
    for k, (name, ns, msg) in enumerate(m["/chaser/pose"]):
        assert name == "geometry_msgs/PoseStamped" and ns == round(t[k] * 1e9)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == ns and msg.header.frame_id == "lab"
        p, q = msg.pose.position, msg.pose.orientation
        assert [p.x, p.y, p.z] == pytest.approx([log.column(f"chaser_{c}")[k] for c in "xyz"], abs=tol)
        assert [q.w, q.x, q.y, q.z] == pytest.approx([log.column(f"chaser_q{c}")[k] for c in "wxyz"], abs=tol)
    tw = np.array([[x.twist.linear.x, x.twist.angular.z] for _, _, x in m["/target/twist"]])
    np.testing.assert_allclose(tw, np.column_stack([log.column("target_vx"), log.column("target_wz")]), atol=tol)
    f = np.array([x.wrench.force.x for _, _, x in m["/chaser/thrust"]])
    np.testing.assert_allclose(f, log.column("chaser_cmd_fx"), atol=tol)
    assert np.abs(f).max() > 1.0  # (the controller's thrust is in it)
    contact = np.array([x.wrench.force.x for _, _, x in m["/contact/applied"]])
    np.testing.assert_allclose(contact, log.column("applied_contact"), atol=tol)
    name, _, joints = m["/slide/joints"][-1]
    assert name == "sensor_msgs/JointState" and list(joints.name) == ["aux", "l1", "l2", "l3", "l4", "l5", "l6"]
    np.testing.assert_allclose(joints.position, [log.column(c)[-1] for c in
                                                 ("slide_aux", *(f"slide_l{i}" for i in range(1, 7)))], atol=tol)


def test_a_lab_run_s_log_has_its_modes_events_feedback_and_sensors(tmp_path):
    from rss_pin.hardware.runlog import RunLogWriter
    from rss_pin.hardware.runtime import LAB_COLUMNS, MODES

    path = tmp_path / "run.parquet"
    w = RunLogWriter(path, list(LAB_COLUMNS), {"config": {}, "modes": MODES}, rows_per_part=8)
    modes = ["tare"] * 3 + ["run"] * 10 + ["stopping"] * 2 + ["held"] * 2
    for k, mode in enumerate(modes):
        r = w.row()
        r[:] = 0.0
        r[LAB_COLUMNS.index("t")] = 0.004 * k
        r[LAB_COLUMNS.index("mode")] = MODES.index(mode)
        r[LAB_COLUMNS.index("chaser_qw")] = r[LAB_COLUMNS.index("target_qw")] = 1.0
        r[LAB_COLUMNS.index("chaser_x")] = 0.001 * k
        r[LAB_COLUMNS.index("slide_fb_l3")] = 0.5 + k
        r[LAB_COLUMNS.index("rotary_raw_tz")] = -2.0 * k
    w.event(t=0.052, event="hold", reason="test")
    w.close({"ticks": len(modes)})
    out = export_mcap(path, tmp_path / "run.mcap")
    m = _messages(tmp_path / "run.mcap")
    assert out["ticks"] == 10 and len(m["/chaser/pose"]) == 10  # the run's rows only
    assert [x.data for _, _, x in m["/mode"]] == ["tare", "run", "stopping", "held"]
    assert [x.pose.position.x for _, _, x in m["/chaser/pose"]] == pytest.approx([0.001 * k for k in range(3, 13)])
    assert [x.position[3] for _, _, x in m["/slide/joints/feedback"]] == pytest.approx([0.5 + k for k in range(3, 13)])
    assert [x.wrench.torque.z for _, _, x in m["/rotary/wrench"]] == pytest.approx([-2.0 * k for k in range(3, 13)])
    (_, ns, ev), = m["/events"]
    assert json.loads(ev.data) == {"t": 0.052, "event": "hold", "reason": "test"} and ns == 52_000_000


def test_the_cli_exports_and_names_what_is_wrong(docked, tmp_path, capsys):
    _, folder = docked
    assert main(["export", str(folder / "d.parquet"), "--mcap", str(tmp_path / "x.mcap")]) == 0
    assert "/chaser/pose (" in capsys.readouterr().out
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n")
    assert main(["export", str(bad), "--mcap", str(tmp_path / "y.mcap")]) == 2
    assert "no column 'chaser_x'" in capsys.readouterr().err and not (tmp_path / "y.mcap").exists()
    (tmp_path / "bad.txt").write_text("x")
    with pytest.raises(InputFileError, match="a run log is a .parquet or .csv file"):
        export_mcap(tmp_path / "bad.txt", tmp_path / "z.mcap")
