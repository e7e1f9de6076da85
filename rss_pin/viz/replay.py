"""Replay a run log in 3-D: ``rss-pin view LOG [--html OUT.html]``.

:func:`read_run` opens any of rss_pin's run logs and says what it holds:

* ``simulate`` (CSV or Parquet, :data:`rss_pin.allocation.sim.COLUMNS`): one platform; its plate's
  pose is the log's own (``aux``, ``plat_*``), taken to the full closed configuration;
* ``dock`` (CSV or Parquet, :data:`rss_pin.simulator.loop.COLUMNS`): both platforms at their
  commanded joints (``*_aux``, ``*_l1..6``, through forward kinematics), the contact force;
* ``lab`` (the Parquet dataset folder of ``rss-pin lab run``): both platforms at the joints their
  drives reported (``*_fb_*``), the contact force as the loop applied it.

:class:`Frames` samples a run at no more than 30 frames per second of its time and holds every
platform's full configuration at each frame; :class:`ReplayApp` puts them on a viser server with
a timeline (slider, play/pause, speed) and uPlot plots of the log's key columns with a marker at
the current time; :func:`export_html` writes the same frames as a self-contained page (viser's
scene serializer: its own player, no server).
"""

from __future__ import annotations

import contextlib
import io
import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputFileError
from ..io import LazyColumns, log_columns
from ..platform.kinematics import ForwardKinematics, closed_configuration
from ..simulator.lab import Lab, load_lab
from .scene import LabScene

MAX_FPS = 30.0
SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x")
PLOT_POINTS = 600  # a plot's points (the log decimated): what a client redraws at each marker move
_AXES = ("aux", "l1", "l2", "l3", "l4", "l5", "l6")
_POSE = ("plat_x", "plat_y", "plat_z", "plat_roll", "plat_pitch", "plat_yaw")


@dataclass(eq=False)
class Run:
    """A run log, as drawn.

    Attributes:
        path: The log.
        kind: ``"simulate"``, ``"dock"`` or ``"lab"``.
        t: ``(N,)`` time of each row [s].
        lab: The lab layout the platforms stand in.
        platforms: The platforms drawn, by name.
        joints: ``{name: (N, 7)}`` aux and leg lengths (``dock``, ``lab``).
        offsets: ``{name: (N, 7)}`` aux and the plate's offset from neutral (``simulate``).
        force: ``(N,)`` the contact force between the payloads [N] (``dock``, ``lab``), or ``None``.
        plots: ``[(title, [(label, (N,) values)])]``: the plots beside the scene.
    """

    path: Path
    kind: str
    t: np.ndarray
    lab: Lab
    platforms: list
    joints: dict = field(default_factory=dict)
    offsets: dict = field(default_factory=dict)
    force: np.ndarray | None = None
    plots: list = field(default_factory=list)


def _finite_columns(path, cols: dict, names) -> dict:
    """The named columns, each required present and finite (the error names column and row)."""
    if isinstance(cols, LazyColumns):
        cols.load([c for c in names if c in cols])
    out = {}
    for c in names:
        if c not in cols:
            raise InputFileError(path, None, c, f"missing column (the log has {', '.join(cols)})")
        v = np.asarray(cols[c], float)
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise InputFileError(path, None, c, f"row {int(bad[0])}: {float(v[bad[0]])!r} is not a finite number")
        out[c] = v
    return out


def read_run(path, platform: str | None = None, layout=None) -> Run:
    """Open a run log of ``rss-pin simulate``, ``dock`` or ``lab run`` (see the module).

    Args:
        path: The log: a CSV or Parquet file, or a lab run's folder.
        platform: The platform of a ``simulate`` log in CSV (which does not name it; Parquet does).
        layout: A lab layout YAML (default: the log's own, else the shipped one).

    Returns:
        The run: its kind, times, each platform's configurations, contact and plots.

    Raises:
        InputFileError: The file cannot be read, or a column is missing or wrong (the file and the
            column named).
    """
    path = Path(path)
    cols, meta, fmt = log_columns(path)
    names = set(cols)
    config = meta.get("config", {}) if isinstance(meta, dict) else {}
    if layout is None and isinstance(config, dict):
        layout = config.get("layout") or config.get("lab")
    if fmt == "lab" or "slide_aux" in names or meta.get("kind") == "dock":
        kind = "lab" if fmt == "lab" else "dock"
        lab = load_lab(layout)
        src = "{p}_fb_{a}" if kind == "lab" else "{p}_{a}"
        plats = [lab.chaser.platform.name, lab.target.platform.name]
        need = ["t"] + [src.format(p=p, a=a) for p in plats for a in _AXES]
        if isinstance(cols, LazyColumns):  # a dock log in CSV: everything drawn, in one pass
            cols.load([x for x in (*need, "applied_contact", "energy", "contact_force") if x in cols])
        c = _finite_columns(path, cols, need)
        t = c["t"]
        joints = {p: np.column_stack([c[src.format(p=p, a=a)] for a in _AXES]) for p in plats}
        # the contact force: the emulated lab's truth where the log has it, else what the loop applied
        plot = _finite_columns(path, cols, ["applied_contact", "energy"])
        force = plot["applied_contact"]
        if "contact_force" in names:
            truth = np.asarray(cols["contact_force"], float)
            force = np.where(np.isfinite(truth), truth, force)
        plots = [("contact force [N]", [("contact", force), ("applied", plot["applied_contact"])]),
                 ("energy of both spacecraft [J]", [("energy", plot["energy"])])]
        return Run(path, kind, t, lab, plats, joints=joints, force=force, plots=plots)
    if "plat_x" in names or "ws_aux" in names:
        name = meta.get("platform") if isinstance(meta, dict) else None
        name = name or platform
        if name is None:
            raise InputFileError(path, None, None, "a simulate log in CSV does not name its platform: "
                                 "pass --platform slide or rotary")
        if platform is not None and platform != name:
            raise InputFileError(path, None, None, f"the log is of platform {name!r}, not {platform!r}")
        lab = load_lab(layout)
        plats = [s.platform.name for s in (lab.chaser, lab.target)]
        if name not in plats:
            raise InputFileError(path, None, None, f"platform {name!r} is not in the lab layout "
                                 f"{lab.source} ({', '.join(plats)})")
        c = _finite_columns(path, cols, ["t", "aux", *_POSE, "e", "ws_plat", "ws_aux"])
        offsets = {name: np.column_stack([c["aux"]] + [c[k] for k in _POSE])}
        plots = [("e = ws_plat - ws_aux", [("e", c["e"])]),
                 ("workspace ratios", [("ws_plat", c["ws_plat"]), ("ws_aux", c["ws_aux"])])]
        return Run(path, "simulate", c["t"], lab, [name], offsets=offsets, plots=plots)
    raise InputFileError(path, None, None, "not a run log of rss-pin simulate, dock or lab run "
                         "(expected the columns aux, plat_x, ... or slide_aux, rotary_aux, ...; "
                         f"the file has {', '.join(sorted(names)) or 'none'})")


class Frames:
    """A run sampled for drawing: at most ``fps`` frames per second of log time.

    Attributes:
        index: ``(F,)`` the log rows drawn.
        t: ``(F,)`` their times.
        q: ``{name: (F, nq)}`` every platform's full closed configuration at each frame.
        contact: ``(F, 2, 3)`` the contact arrow at each frame in {L}: the probe's tip and the
            force on the target; ``None`` for a run without contact.
    """

    def __init__(self, run: Run, fps: float = MAX_FPS):
        self.run = run
        t = run.t
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
        step = max(1, math.ceil(1.0 / (fps * dt) - 1e-9)) if dt > 0 else 1
        idx = np.arange(0, len(t), step)
        if idx[-1] != len(t) - 1:  # the last row is always drawn; no two frames closer than a step
            if len(idx) > 1:
                idx[-1] = len(t) - 1
            else:
                idx = np.append(idx, len(t) - 1)
        self.index = idx
        self.t = t[idx]
        sides = {s.platform.name: s for s in (run.lab.chaser, run.lab.target)}
        self.q = {}
        for name in run.platforms:
            P = sides[name].platform
            qs = np.empty((len(idx), P.model.nq))
            if run.kind == "simulate":
                for k, i in enumerate(idx):
                    o = run.offsets[name][i]
                    p, R = P.pose_from_offset(o[1:])
                    qs[k] = closed_configuration(P, p, R, o[0], check=False)
            else:
                fk = ForwardKinematics(P)
                for k, i in enumerate(idx):
                    j = run.joints[name][i]
                    p, R = fk.solve(j[1:], check=False)  # warm-started frame to frame
                    qs[k] = closed_configuration(P, p, R, j[0], check=False)
            self.q[name] = qs
        self.contact = None
        if run.force is not None:
            self.contact = np.array([contact_arrow(run.lab, self.configurations(k), run.force[i])
                                     for k, i in enumerate(self.index)])

    def __len__(self) -> int:
        return len(self.index)

    def configurations(self, k: int) -> dict:
        """Each platform's full configuration at a frame.

        Args:
            k: The frame.

        Returns:
            ``{platform name: q}``.
        """
        return {name: q[k] for name, q in self.q.items()}

    def arrow(self, k: int):
        """The contact's arrow at a frame.

        Args:
            k: The frame.

        Returns:
            ``(point, force)`` in {L}, or ``None`` for a log without contact.
        """
        return None if self.contact is None else (self.contact[k, 0], self.contact[k, 1])


def contact_arrow(lab: Lab, configurations: dict, force: float) -> tuple[np.ndarray, np.ndarray]:
    """The contact's arrow at the platforms' full configurations.

    Args:
        lab: The layout.
        configurations: Each platform's full configuration by name.
        force: The contact force [N].

    Returns:
        ``(point, force)`` in {L}: the chaser's probe tip, and the push on the target (against the
        face's outward normal).
    """
    ch, tg = lab.chaser, lab.target
    Tc = sensor_in_lab(ch, configurations[ch.platform.name])
    Tt = sensor_in_lab(tg, configurations[tg.platform.name])
    return Tc.act(ch.point_S), -(Tt.rotation @ tg.normal_S) * force


def sensor_in_lab(side, q) -> pin.SE3:
    """A side's sensor frame {S} in {L}.

    Args:
        side: The layout's side.
        q: Its platform's full configuration.

    Returns:
        The placement of {S} in {L}.
    """
    P = side.platform
    data = P.model.createData()
    pin.framesForwardKinematics(P.model, data, np.asarray(q, float))
    return side.T_L0 * data.oMf[P.model.getFrameId("fts")]


def _decimate(n: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, PLOT_POINTS)).round().astype(int))


class ReplayApp:
    """A run on a viser server: the scene, a timeline (slider, play/pause, speed) and the plots
    with a marker at the current time.

    Args:
        run: The run (:func:`read_run`).
        server: A ``viser.ViserServer``.
        fps: Frames per second of log time, at most :data:`MAX_FPS`.
    """

    def __init__(self, run: Run, server, fps: float = MAX_FPS):
        import viser.uplot as uplot

        self.run, self.server = run, server
        self.frames = Frames(run, min(fps, MAX_FPS))
        self.scene = LabScene(server, run.lab, run.platforms)
        F = self.frames
        gui = server.gui
        gui.add_markdown(f"**{run.kind}** · `{run.path.name}` · {F.t[-1] - F.t[0]:.2f} s")
        self.slider = gui.add_slider("time [s]", min=float(F.t[0]), max=float(F.t[-1]),
                                     step=float(np.min(np.diff(F.t))) if len(F) > 1 else 1.0,
                                     initial_value=float(F.t[0]))
        self.play = gui.add_button("play / pause")
        self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x")
        self.playing = False
        self._plot_idx = _decimate(len(run.t))
        self.plots = []
        for title, series in run.plots:
            x = run.t[self._plot_idx]
            data = (x,) + tuple(v[self._plot_idx] for _, v in series) + (np.full(len(x), np.nan),)
            specs = ((uplot.Series(label="t [s]"),)
                     + tuple(uplot.Series(label=lab, stroke=c, width=1.5)
                             for (lab, _), c in zip(series, ("#1f77b4", "#ff7f0e", "#2ca02c"), strict=False))
                     + (uplot.Series(label="now", stroke="#d62728", points={"show": True, "size": 9}, width=0),))
            self.plots.append((gui.add_uplot(data, specs, title=title, aspect=1.6,
                                             scales={"x": {"time": False}}), series))
        self.k = -1
        self.slider.on_update(lambda _: self.show_time(self.slider.value))
        self.play.on_click(lambda _: self.toggle())
        self.show(0)
        self._stop = threading.Event()
        self._player = threading.Thread(target=self._play_loop, name="rss-pin-replay", daemon=True)
        self._player.start()

    def frame_at(self, t: float) -> int:
        """The frame at a time of the log.

        Args:
            t: The time [s].

        Returns:
            The last frame at or before ``t``, within the run.
        """
        F = self.frames
        return int(np.clip(np.searchsorted(F.t, t - 1e-12), 0, len(F) - 1))

    def show_time(self, t: float) -> None:
        """Draw the frame at a time of the log.

        Args:
            t: The time [s].
        """
        self.show(self.frame_at(t))

    def show(self, k: int, plots: bool = True) -> None:
        """Draw a frame and move the plots' markers to its time.

        Args:
            k: The frame.
            plots: Move the markers too.
        """
        if k == self.k:
            return
        self.k = k
        F = self.frames
        self.scene.show(F.configurations(k), F.arrow(k))
        if plots:
            self._mark(F.index[k])

    def _mark(self, row: int) -> None:
        j = int(np.argmin(np.abs(self._plot_idx - row)))
        for handle, series in self.plots:
            data = list(handle.data)
            now = np.full(len(self._plot_idx), np.nan)
            now[j] = series[0][1][self._plot_idx[j]]
            data[-1] = now
            handle.data = tuple(data)

    def toggle(self) -> None:
        """Play, or pause; from the start again when at the end."""
        if not self.playing and self.slider.value >= self.frames.t[-1]:
            self.slider.value = float(self.frames.t[0])  # from the start again
        self.playing = not self.playing

    def _play_loop(self) -> None:
        """Advance the slider in wall time while playing (at most :data:`MAX_FPS` a second)."""
        last = time.perf_counter()
        while not self._stop.wait(1.0 / MAX_FPS):
            now = time.perf_counter()
            if self.playing:
                speed = float(self.speed.value.rstrip("x"))
                t = min(float(self.slider.value) + speed * (now - last), float(self.frames.t[-1]))
                self.slider.value = t
                if t >= self.frames.t[-1]:
                    self.playing = False
            last = now

    def close(self) -> None:
        """Stop the player's thread."""
        self._stop.set()
        self._player.join(timeout=2.0)


def open_server(host: str = "127.0.0.1", port: int = 8080):
    """A viser server, its banner not printed (rss_pin says where it listens).

    Args:
        host: The address to listen on.
        port: The port (0: any free one; ``get_port`` tells which).

    Returns:
        The ``viser.ViserServer``.
    """
    import viser

    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(host=host, port=port, verbose=False)


def stop_server(server) -> None:
    """Stop a server of :func:`open_server`, quietly.

    Args:
        server: The server.
    """
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()


def export_html(run: Run, out, fps: float = MAX_FPS, dark_mode: bool = False) -> Path:
    """The run's frames as one self-contained HTML page (viser's player; no server needed).

    Args:
        run: The run (:func:`read_run`).
        out: The HTML file.
        fps: Frames per second of log time, at most :data:`MAX_FPS`.
        dark_mode: Use viser's dark theme.

    Returns:
        The path written.

    Raises:
        OutputFileError: ``out`` cannot be written.
    """
    from ..io import writable

    out = writable(out)
    frames = Frames(run, min(fps, MAX_FPS))
    server = open_server(port=0)
    try:
        scene = LabScene(server, run.lab, run.platforms)
        scene.show(frames.configurations(0), frames.arrow(0))
        rec = server.get_scene_serializer()
        for k in range(len(frames)):
            if k:
                rec.insert_sleep(float(frames.t[k] - frames.t[k - 1]))
                scene.show(frames.configurations(k), frames.arrow(k))
        if len(frames) > 1:
            rec.insert_sleep(float(np.median(np.diff(frames.t))))
        html = rec.as_html(dark_mode=dark_mode)
    finally:
        stop_server(server)
    out.write_text(html, encoding="utf-8")
    return out


def serve(run: Run, host: str = "127.0.0.1", port: int = 8080, duration: float | None = None, ready=None) -> None:
    """Serve the replay until Ctrl-C, or for a while.

    Args:
        run: The run (:func:`read_run`).
        host: The address to listen on.
        port: The port (0: any free one).
        duration: How long to serve [s] (``None``: until Ctrl-C).
        ready: Called with the URL once the server listens.
    """
    server = open_server(host, port)
    app = ReplayApp(run, server)
    url = f"http://{host}:{server.get_port()}"
    if ready is not None:
        ready(url)
    try:
        end = None if duration is None else time.monotonic() + duration
        while end is None or time.monotonic() < end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        app.close()
        stop_server(server)
