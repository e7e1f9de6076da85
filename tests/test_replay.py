"""rss_pin.viz.replay: run logs in 3-D -- read, drawn where the log says, served, exported, and
seen in a real browser (Debian's chromium, driven by Playwright).

The scene's poses are compared with Pinocchio's forward kinematics of the logged configuration
(to 1e-9); the plate and the payload with the log's own columns. The browser test waits for the
client to say it is connected, then holds a screenshot of the platforms' region to be not blank,
and to change when the timeline moves. Under CI (``CI`` set; ``.ci/run`` sets it and installs
chromium) a missing browser fails the test instead of skipping it.
"""

import base64
import time
import urllib.request

import numpy as np
import pinocchio as pin
import pytest
from conftest import open_page, poll, screen_region

from rss_pin.allocation.sim import run as simulate
from rss_pin.cli import main
from rss_pin.errors import InputFileError
from rss_pin.hardware.runlog import RunLogWriter
from rss_pin.hardware.runtime import LAB_COLUMNS, LCOL
from rss_pin.platform.kinematics import closed_configuration, forward_kinematics
from rss_pin.platform.model import load_platform
from rss_pin.simulator.loop import COLUMNS, dock
from rss_pin.viz.replay import Frames, ReplayApp, export_html, open_server, read_run, stop_server
from rss_pin.viz.scene import visual_model

AXES = ("aux", "l1", "l2", "l3", "l4", "l5", "l6")


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    dk = dock({"duration": 2.5})  # the contact begins at about 2.0 s
    dk.save(d / "dock.parquet")
    dk.save(d / "dock.csv")
    sim = simulate(load_platform("rotary"), "impulse", duration=1.0)
    sim.save(d / "sim.parquet")
    sim.save(d / "sim.csv")
    # a lab run's log folder: the docking's rows, the drives' feedback where it was commanded, and
    # no contact truth (a real lab has none)
    w = RunLogWriter(d / "lab.parquet", LAB_COLUMNS, {"config": {"layout": None}}, 100)
    for r in dk.data:
        row = w.row()
        row[: len(COLUMNS)] = r
        row[LCOL["contact_force"]] = np.nan
        for p in ("slide", "rotary"):
            for a in AXES:
                row[LCOL[f"{p}_fb_{a}"]] = r[COLUMNS.index(f"{p}_{a}")]
    w.close({"ticks": len(dk.data)})
    return d, dk, sim


def _node_poses_match_fk(app, run, k):
    """The scene at frame k against Pinocchio's FK of the logged configuration: the frame's full
    configuration is the log's (its legs the logged ones; its plate the one an independent forward
    kinematics finds, to that solver's tolerance), and every node sits where Pinocchio puts it."""
    nodes = app.scene.node_poses()
    i = app.frames.index[k]
    sides = {s.platform.name: s for s in (run.lab.chaser, run.lab.target)}
    for name in run.platforms:
        side = sides[name]
        P = side.platform
        q = app.frames.q[name][k]
        if run.kind == "simulate":
            o = run.offsets[name][i]
            p, R = P.pose_from_offset(o[1:])
            aux = o[0]
            tol = 1e-12
        else:
            j = run.joints[name][i]
            p, R = forward_kinematics(P, j[1:])
            aux = j[0]
            tol = 1e-7
        assert np.abs(closed_configuration(P, p, R, aux, check=False) - q).max() < tol
        gm = visual_model(P, side)
        data, gdata = P.model.createData(), pin.GeometryData(gm)
        pin.forwardKinematics(P.model, data, q)
        pin.updateGeometryPlacements(P.model, data, gm, gdata)
        for g, M in zip(gm.geometryObjects, gdata.oMg, strict=True):
            got, want = nodes[f"{name}/{g.name}"], side.T_L0 * M
            assert np.abs(got.translation - want.translation).max() < 1e-9, g.name
            assert np.abs(got.rotation - want.rotation).max() < 1e-9, g.name
        if run.kind != "simulate":  # the closed chain's legs are the logged ones
            lengths = P.retracted_offset + q[P.leg_q_index[:, 2]]
            assert np.abs(lengths - run.joints[name][i][1:]).max() < 1e-9
    return nodes


@pytest.fixture(scope="module")
def server():
    s = open_server(port=0)
    yield s
    stop_server(s)


def test_dock_log_drawn_where_the_log_says(logs, server):
    d, dk, _ = logs
    for path in (d / "dock.parquet", d / "dock.csv"):
        run = read_run(path)
        assert run.kind == "dock" and run.platforms == ["slide", "rotary"]
        assert np.allclose(run.force, dk.column("contact_force"))
    app = ReplayApp(read_run(d / "dock.parquet"), server)
    try:
        F = app.frames
        assert len(F) <= 2.5 * 30 + 2 and F.index[-1] == len(dk.data) - 1
        assert np.all(np.diff(F.t) >= 1 / 30 - 1e-9)
        for k in np.linspace(0, len(F) - 1, 6).astype(int):
            app.slider.value = float(F.t[k])  # the timeline moves the scene
            assert app.k == k
            _node_poses_match_fk(app, app.run, k)
            # the payload carries its spacecraft: the chaser's centre of mass, one tick on (the
            # joints of a row are the commands for the next), is where the log has it
            i = min(F.index[k] + 1, len(dk.data) - 1)
            side = app.run.lab.chaser
            S = _sensor(side, F.q["slide"][k])
            com = [dk.column(f"chaser_{c}")[i] for c in "xyz"]
            assert np.abs(S.act(side.com_S) - com).max() < 1e-6
        # the contact arrow at the frame of the largest force: at the probe's tip, along +x of {L}
        k = int(np.argmax(np.abs(F.run.force[F.index])))
        app.slider.value = float(F.t[k])
        assert app.scene.arrow.visible
        a, b = np.asarray(app.scene.arrow.points)[0]
        assert (b - a)[0] > 0 and np.abs((b - a)[1:]).max() < 0.05 * (b - a)[0]
    finally:
        app.close()


def _sensor(side, q):
    P = side.platform
    data = P.model.createData()
    pin.framesForwardKinematics(P.model, data, q)
    return side.T_L0 * data.oMf[P.model.getFrameId("fts")]


def test_simulate_log_plate_where_the_log_says(logs, server):
    d, _, sim = logs
    run = read_run(d / "sim.parquet")
    assert run.kind == "simulate" and run.platforms == ["rotary"]
    assert read_run(d / "sim.csv", platform="rotary").t.shape == run.t.shape
    app = ReplayApp(run, server)
    try:
        F = app.frames
        side = run.lab.target
        for k in (0, len(F) // 2, len(F) - 1):
            app.show(k)
            nodes = _node_poses_match_fk(app, run, k)
            i = F.index[k]
            ee = np.array([sim.column(f"ee_{c}")[i] for c in ("x", "y", "z")])
            plate = side.T_L0.inverse() * nodes["rotary/plate_0"]  # the plate in the platform's {0}
            assert np.abs(plate.translation - ee).max() < 1e-9
    finally:
        app.close()


def test_lab_log_uses_the_drives_feedback(logs):
    d, dk, _ = logs
    run = read_run(d / "lab.parquet")
    assert run.kind == "lab"
    assert np.allclose(run.joints["slide"][:, 0], dk.column("slide_aux"))
    assert np.allclose(run.force, dk.column("applied_contact"))  # no truth: what the loop applied
    Frames(run)


def test_server_answers_with_viser_page(logs, server):
    app = ReplayApp(read_run(logs[0] / "sim.parquet"), server)
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{server.get_port()}/", timeout=10) as r:
            assert r.status == 200
            assert "<title>Viser</title>" in r.read().decode()
    finally:
        app.close()


def _recording(html: str) -> dict:
    import msgspec
    import zstandard

    start = html.index('window.__VISER_EMBED_DATA__="') + len('window.__VISER_EMBED_DATA__="')
    raw = base64.b64decode(html[start: html.index('"', start)])
    inner = zstandard.ZstdDecompressor().decompress(raw[8:], max_output_size=int.from_bytes(raw[:8], "little"))
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8: 8 + n])


def test_export_html_holds_scene_and_frames(logs, tmp_path):
    run = read_run(logs[0] / "dock.parquet")
    out = export_html(run, tmp_path / "replay.html")
    html = out.read_text()
    assert html.startswith("<!") and "<title>Viser</title>" in html
    rec = _recording(html)
    F = Frames(run)
    assert abs(rec["durationSeconds"] - (F.t[-1] - F.t[0]) - np.median(np.diff(F.t))) < 1e-9
    times = sorted({m[0] for m in rec["messages"]})
    assert len(times) == len(F)  # a frame at each time
    text = repr(rec["messages"])
    for node in ("/slide/visual/plate_0", "/rotary/visual/hardware_plate", "/slide/visual/hardware_probe",
                 "/contact"):
        assert node in text


def test_view_cli(logs, tmp_path, capsys):
    d = logs[0]
    assert main(["view", str(d / "sim.parquet"), "--html", str(tmp_path / "s.html")]) == 0
    assert (tmp_path / "s.html").stat().st_size > 100_000
    t0 = time.monotonic()
    assert main(["view", str(d / "sim.parquet"), "--port", "0", "--duration", "0.5"]) == 0
    assert time.monotonic() - t0 < 30
    assert "http://127.0.0.1:" in capsys.readouterr().out


# -- bad input ---------------------------------------------------------------------------------------

def test_not_a_run_log(tmp_path):
    from rss_pin.io import LOG_COLUMNS

    p = tmp_path / "sensor.csv"
    p.write_text(",".join(LOG_COLUMNS) + "\n" + ",".join(["0"] * len(LOG_COLUMNS)) + "\n")
    with pytest.raises(InputFileError, match=r"sensor\.csv: not a run log"):
        read_run(p)
    with pytest.raises(InputFileError, match="cannot open: No such file"):
        read_run(tmp_path / "missing.parquet")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputFileError, match="not a lab run log"):
        read_run(tmp_path / "empty")


def test_missing_or_bad_column_is_named(logs, tmp_path):
    d = logs[0]
    lines = (d / "dock.csv").read_text().splitlines()
    header = lines[0].split(",")
    j = header.index("rotary_l3")
    drop = "\n".join(",".join(c for k, c in enumerate(line.split(",")) if k != j) for line in lines) + "\n"
    (tmp_path / "drop.csv").write_text(drop)
    with pytest.raises(InputFileError, match=r"drop\.csv.*column 'rotary_l3': missing column"):
        read_run(tmp_path / "drop.csv")
    rows = [line.split(",") for line in lines]
    rows[5][header.index("slide_l2")] = "nan"
    (tmp_path / "nan.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    with pytest.raises(InputFileError, match=r"nan\.csv, line 6, column 'slide_l2'"):
        read_run(tmp_path / "nan.csv")
    with pytest.raises(InputFileError, match="pass --platform"):
        read_run(d / "sim.csv")
    with pytest.raises(InputFileError, match="of platform 'rotary', not 'slide'"):
        read_run(d / "sim.parquet", platform="slide")


def test_view_cli_bad_input(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nope.csv")]) == 2
    err = capsys.readouterr().err
    assert "nope.csv" in err and "cannot open: No such file or directory" in err


# -- a real browser ----------------------------------------------------------------------------------

def test_browser_shows_platforms_and_follows_the_timeline(logs, browser, server):
    app = ReplayApp(read_run(logs[0] / "dock.parquet"), server)
    page = None
    try:
        page = open_page(browser, f"http://127.0.0.1:{server.get_port()}/")

        last = [None]

        def drawn():
            """The platforms drawn (darker than the background and the grid), and still: the same
            picture twice, so that what changes next is the timeline's doing."""
            r = screen_region(page)
            prev, last[0] = last[0], r
            if not ((r < 200).mean() > 0.05 and r.std() > 20) or prev is None:
                return None
            return r if (np.abs(r - prev) > 40).mean() < 1e-4 else None

        first = poll(drawn, 90, "the platforms to be drawn, and still")
        app.slider.value = float(app.frames.t[-1])

        def moved():
            r = screen_region(page)
            return r if (np.abs(r - first) > 40).mean() > 0.002 else None

        poll(moved, 60, "the scene to change with the timeline")
    finally:
        if page is not None:
            page.close()
        app.close()
