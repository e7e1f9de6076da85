"""The live view (``--view`` on ``simulate``, ``dock`` and ``lab run``): the run as it happens.

The loop's only part is :meth:`LiveView.push`, once a tick: it copies the few columns the view
needs out of the tick's log row into shared memory (a sequence-locked slot: the newest row wins,
no queue, no lock, no allocation; about a microsecond). The view itself -- the viser server, the
forward kinematics, the scene's updates -- runs in a process of its own that reads the slot at
most :data:`~rss_pin.viz.replay.MAX_FPS` times a second: a thread in the loop's process would share
the loop's interpreter lock, and its work would land in the loop's ticks.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from multiprocessing import shared_memory

import numpy as np

from ..errors import RssPinError
from .replay import _AXES, MAX_FPS

#: What the view reads from each kind of log row: its columns, by name.
_SIM = ["t", "aux", "l1", "l2", "l3", "l4", "l5", "l6", "e", "ws_plat", "ws_aux"]


def _columns(kind: str) -> list:
    if kind == "simulate":
        return _SIM
    src = "{p}_fb_{a}" if kind == "lab" else "{p}_{a}"
    return (["t"] + [src.format(p=p, a=a) for p in ("slide", "rotary") for a in _AXES]
            + ["contact_force", "applied_contact", "energy"])


class LiveView:
    """A view of a running loop, in a process of its own, on ``http://host:port``.

    Args:
        kind: ``"simulate"``, ``"dock"`` or ``"lab"``: the rows :meth:`push` receives.
        columns: The names of the row's columns (the log's ``COLUMNS``).
        platform: The platform of a ``simulate`` run.
        layout: A lab layout YAML (default: the shipped one).
        host, port: Where the view listens (``port=0``: any free port; :attr:`url` tells).
        pace: Hold :meth:`push` until the row's time has passed in wall time since the first row,
            so that a simulated run (faster than real time) plays at the lab's own pace; the loop's
            work per tick is unchanged, only the waits between ticks. Not for a real-time loop.
        timeout: Seconds to wait for the view to listen.
    """

    def __init__(self, kind: str, columns, platform: str | None = None, layout=None, host: str = "127.0.0.1",
                 port: int = 8080, pace: bool = False, timeout: float = 60.0):
        names = _columns(kind)
        columns = list(columns)
        missing = [c for c in names if c not in columns]
        if missing:
            raise RssPinError(f"live view: the {kind} rows lack the column {missing[0]!r}")
        self.kind = kind
        self._idx = np.array([columns.index(c) for c in names])
        self._t = columns.index("t")
        self._pace = pace
        self._wall0 = None
        self._shm = shared_memory.SharedMemory(create=True, size=8 * (1 + len(names)))
        self._slot = np.ndarray((1 + len(names),), np.float64, self._shm.buf)
        self._slot[:] = np.nan
        self._slot[0] = 0.0
        # a program of its own (not multiprocessing's spawn, which would import the caller's main
        # module again: a script without the __main__ guard would start its run twice); it stops
        # when its stdin closes -- at close(), or when this process dies, however it dies
        spec = {"shm": self._shm.name, "kind": kind, "n": len(names), "platform": platform,
                "layout": None if layout is None else str(layout), "host": host, "port": port}
        self._proc = subprocess.Popen([sys.executable, "-m", "rss_pin.viz._view_process", json.dumps(spec)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        line = _first_line(self._proc.stdout, timeout)
        if not line.startswith("ready "):
            self.close()
            why = line[len("error "):] if line.startswith("error ") else f"no server after {timeout:g} s"
            raise RssPinError(f"live view on {host}:{port}: {why.strip()}")
        self.url = line.split()[1]

    def push(self, row) -> None:
        """Give the view a tick's log row; the newest wins, and the view draws what it finds.

        Args:
            row: The row, as the run's log has it.
        """
        s = self._slot
        seq = s[0]
        s[0] = seq + 1.0  # odd: being written
        s[1:] = row[self._idx]
        s[0] = seq + 2.0
        if self._pace:
            now = time.perf_counter()
            if self._wall0 is None:
                self._wall0 = now - row[self._t]
            wait = self._wall0 + row[self._t] - now
            if wait > 0:
                time.sleep(wait)

    def close(self) -> None:
        """Stop the view's process and free the slot."""
        if getattr(self, "_proc", None) is not None:
            try:
                self._proc.stdin.close()  # its signal to stop
                self._proc.wait(timeout=10.0)
            except (OSError, subprocess.TimeoutExpired):
                self._proc.kill()
                self._proc.wait(timeout=5.0)
            self._proc.stdout.close()
            self._proc = None
        if getattr(self, "_shm", None) is not None:
            self._slot = None
            self._shm.close()
            self._shm.unlink()
            self._shm = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _read_seq(slot) -> tuple[float, np.ndarray] | None:
    """``(sequence, row)``: a consistent copy of the slot, or ``None`` (nothing pushed yet, or a
    push in progress each time it looked)."""
    for _ in range(100):
        s1 = slot[0]
        if s1 % 2.0 == 1.0:
            continue
        row = slot[1:].copy()
        if slot[0] == s1:
            return (s1, row) if s1 > 0 else None
    return None


class _Viewer:
    """The view process's scene and plots (rolling, the last :data:`WINDOW` seconds)."""

    WINDOW = 10.0

    def __init__(self, server, kind: str, platform, layout):
        import viser.uplot as uplot

        from ..platform.kinematics import ForwardKinematics, closed_configuration
        from ..simulator.lab import load_lab
        from .replay import contact_arrow
        from .scene import LabScene

        self.kind = kind
        self.lab = load_lab(layout)
        sides = [self.lab.chaser, self.lab.target]
        names = [platform] if kind == "simulate" else [s.platform.name for s in sides]
        self.sides = {s.platform.name: s for s in sides}
        self.scene = LabScene(server, self.lab, names)
        self.names = names
        self.fk = {n: ForwardKinematics(self.sides[n].platform) for n in names}
        self._closed = closed_configuration
        self._arrow = contact_arrow
        col = {c: i for i, c in enumerate(_columns(kind))}  # the slot's row: the kind's columns, in order
        self._truth, self._applied = col.get("contact_force"), col.get("applied_contact")
        gui = server.gui
        self.status = gui.add_markdown(f"**live {kind}** · waiting for the first tick")
        self.series = ([("e", col["e"]), ("ws_plat", col["ws_plat"])] if kind == "simulate"
                       else [("contact force [N]", col["applied_contact"]), ("energy [J]", col["energy"])])
        self.history: list = []
        self.plots = []
        for label, _ in self.series:
            data = (np.zeros(1), np.zeros(1))
            specs = (uplot.Series(label="t [s]"), uplot.Series(label=label, stroke="#1f77b4", width=1.5))
            self.plots.append(gui.add_uplot(data, specs, title=label, aspect=1.6, scales={"x": {"time": False}}))
        self._last_plot = 0.0

    def draw(self, row: np.ndarray) -> None:
        t = float(row[0])
        qs = {}
        for k, n in enumerate(self.names):
            j = row[1 + 7 * k: 8 + 7 * k]
            if not np.isfinite(j).all():
                return
            p, R = self.fk[n].solve(j[1:], check=False)
            qs[n] = self._closed(self.sides[n].platform, p, R, float(j[0]), check=False)
        arrow = None
        if self.kind != "simulate":  # the contact: the emulated lab's truth where there is one
            f = row[self._truth] if np.isfinite(row[self._truth]) else row[self._applied]
            arrow = self._arrow(self.lab, qs, f)
        self.scene.show(qs, arrow)
        self.history.append(row.copy())
        while self.history and self.history[0][0] < t - self.WINDOW:
            self.history.pop(0)
        now = time.monotonic()
        if now - self._last_plot >= 0.2:  # the plots at 5 Hz: a client redraws them whole
            self._last_plot = now
            h = np.array(self.history)
            self.status.content = f"**live {self.kind}** · t = {t:.2f} s"
            for handle, (_, col) in zip(self.plots, self.series, strict=True):
                y = h[:, col]
                if col == self._applied:
                    y = np.where(np.isfinite(h[:, self._truth]), h[:, self._truth], y)
                handle.data = (h[:, 0], y)


def _first_line(stream, timeout: float) -> str:
    """The first line the view's process writes, or ``""`` after ``timeout`` s."""
    import selectors

    with selectors.DefaultSelector() as sel:
        sel.register(stream, selectors.EVENT_READ)
        if not sel.select(timeout):
            return ""
    return stream.readline()


def _serve(shm_name, kind, n, platform, layout, host, port, ready, stop) -> None:
    """The view process: a viser server drawing the slot's newest row until ``stop`` is set;
    ``ready(line)`` says ``ready URL`` once it listens, or ``error WHY``."""
    try:
        from multiprocessing import resource_tracker

        shm = shared_memory.SharedMemory(name=shm_name)
        # the loop's process owns the segment and unlinks it; this one's tracker must not
        resource_tracker.unregister(shm._name, "shared_memory")
        slot = np.ndarray((1 + n,), np.float64, shm.buf)
        from .replay import open_server, stop_server

        server = open_server(host, port)
        viewer = _Viewer(server, kind, platform, layout)
    except Exception as exc:  # to the loop's process, which raises it
        ready(f"error {exc}")
        return
    ready(f"ready http://{host}:{server.get_port()}")
    seen = 0.0
    failed = False
    try:
        while not stop.wait(1.0 / MAX_FPS):
            if slot[0] != seen:
                got = _read_seq(slot)
                if got is not None:
                    seen, row = got
                    try:
                        viewer.draw(row)
                    except Exception as exc:  # a row the view cannot draw: say so once, draw the next
                        if not failed:
                            print(f"rss-pin view: cannot draw t = {row[0]:g} s: {exc}", file=sys.stderr, flush=True)
                        failed = True
    finally:
        stop_server(server)
        del slot
        shm.close()
