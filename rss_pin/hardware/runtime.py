r"""``rss-pin lab run``: the simulator loop against a lab on the network, in real time, failing safe.

Each tick, at the configured rate on ``CLOCK_MONOTONIC``:

1. read every datagram waiting -- both sensors (:class:`~.clients.RDTClient`), both drives'
   feedback (:class:`~.clients.DriveClient`), the operator streams (and a SpaceMouse's latest
   state, :mod:`.spacemouse`, added to its side's stream), the control socket. They are read as
   they arrive, between ticks (the wait wakes on them, or spins reading them), a drive's feedback
   converted to joints and checked against the commanded stream then, so that the tick finds them
   read: the newest of each is the same, a sample's age counts from its arrival (the sensors' and
   drives' are read once more at the deadline; an operator's or control datagram that arrives in
   its last microseconds waits for the next tick);
2. the watchdogs: a sensor with no new sample for ``watchdog_ticks`` ticks, a non-zero RDT status, a
   reading at the sensor's range, a drive command unanswered for ``watchdog_ticks`` periods, a drive's
   fault bit, a following error above its limit, an operator input that is not finite or beyond
   ``operator.max_force``/``max_torque``, a SpaceMouse that fails to read or goes silent for its
   ``timeout``, the loop itself waking more than ``lateness_ticks`` periods late (its drives
   stopped on their own meanwhile) -- each starts a **hold**, its reason logged and printed;
3. running: the simulator loop's tick (:class:`~rss_pin.simulator.loop.RunLoop`: compensate, both
   spacecraft under the sensed and the operator's wrenches, allocate within the drives' speed,
   acceleration and jerk-aware braking limits); every command then passes the **command gate**
   (position, velocity and acceleration of the stream it continues): one that would break a limit
   is never sent, it starts a hold instead;
4. holding: the spacecraft are frozen, and each platform is brought to rest from the state it was
   commanded in by a jerk-limited ramp (`ruckig <https://ruckig.com>`_, within the drives'
   velocity, acceleration and jerk limits), then held. A hold ends only by a ``resume`` datagram on
   the control socket (``rss-pin lab resume``), and only when no watchdog still fires; the run
   then continues from where the platforms stand, the spacecraft at rest there (its loop built
   when they came to rest, in a pause of the schedule: the resume's tick does not build it);
5. the commands (targets due at the next tick) to both drives, and the tick's row to the log
   (:mod:`.runlog`, written as it runs).

Before the run: the drives' feedback gives where the axes stand; with ``docking.payload:
identified`` an excitation program runs there and the hardware and the sensors' biases are fitted
from it (replacing the layout's hardware and the tare); with ``start: docking`` the
platforms move (jerk-limited) to the docking run's start -- neutral pose, the chaser's aux at the
configured gap -- and, unless identified, the sensors are **tared** at rest: the bias is the mean reading minus the
mounted hardware's expected wrench at the pose it is taken in (so the hardware's weight is not
counted twice, and a tilted tare is as good as a level one). With a compensation that learns the
contact (``model``, ``damping``) the run then measures the drives' response (the probe of
:class:`~rss_pin.simulator.response.Probe`) and makes the calibration touch
(:class:`~rss_pin.simulator.calibration.CalibrationTouch`), and moves back to the start. The
spacecraft then start at rest and a launch of ``launch`` seconds gives them their configured
velocities (no platform can jump to a speed). SIGINT, SIGTERM, a ``stop`` datagram or the end of
``--duration`` make the same controlled stop, then the log is closed and the run ends.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import math
import os
import select
import signal
import sys
import threading
import time

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from .. import units
from .._gc import hold_collections
from ..errors import LabFault, RssPinError
from ..simulator.emulator import PlateFK, Sample
from ..simulator.gnc import ControllerError
from ..simulator.lab import SIDES
from ..simulator.loop import Docking, RunLoop
from ..simulator.summary import ACTIVE_FORCE, COL, COLUMNS
from ..units import with_units
from .clients import DatagramInput, DriveClient, RDTClient, wait_for
from .config import PLATFORMS, layout, set_affinity, set_normal, set_realtime
from .gate import AXES as _AXES
from .gate import Axes, StopRamp
from .protocol import ENABLE, FAULT, HOLD, OPERATOR
from .runlog import RunLogWriter


class Mode(enum.IntEnum):
    """The runtime's phase, logged each tick as the ``mode`` column (its value)."""

    MOVE = 0  # a jerk-limited move to the docking start
    TARE = 1  # at rest, the sensors' bias averaged
    RUN = 2  # the simulator loop
    STOPPING = 3  # a hold's ramp to rest
    HELD = 4  # at rest after a hold
    IDENTIFY = 5  # the excitation program of payload: identified
    PROBE = 6  # the probe motion that measures the drives' response
    CALIBRATE = 7  # the calibration touch


MOVE, TARE, RUN, STOPPING, HELD, IDENTIFY, PROBE, CALIBRATE = Mode
MODES = tuple(m.name.lower() for m in Mode)  # (the log's metadata: a mode's name by its value)
_SENSOR, _DRIVE, _OPERATOR, _CONTROL = range(4)  # the runtime's sockets, by what they carry
LEARNS = ("model", "damping")  # the compensations that learn the contact: the run measures the lab first
_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")
_STREAMS = ("rdt_age", "fb_age", "rdt_lost", "rdt_stale", "rdt_bad", "fb_bad", "fb_stale", "drive_status",
            "following_error")
EXTRA = (["mode", "reason", "compute", "lateness", "missed"]
         + [f"{p}_raw_{c}" for p in PLATFORMS for c in _WRENCH]
         + [f"{p}_fb_{a}" for p in PLATFORMS for a in _AXES]
         + [f"{p}_{k}" for p in PLATFORMS for k in _STREAMS]
         + [f"op_{s}_{c}" for s in SIDES for c in _WRENCH])
LAB_COLUMNS = list(COLUMNS) + EXTRA
LCOL = {c: i for i, c in enumerate(LAB_COLUMNS)}
_STREAM_COLS = {p: np.array([LCOL[f"{p}_{k}"] for k in _STREAMS]) for p in PLATFORMS}  # (each tick's in one write)
LAUNCH = 1.0  # s: the spacecraft reach their configured velocities over this
HYBRID_SPIN = 0.0005  # s before a deadline that wait: hybrid stops sleeping and spins
SWITCH_INTERVAL = 1e-4  # s: the longest another thread of the process (the SpaceMouse's reader) keeps the GIL
TARE_SETTLE = 0.2  # s at rest before the tare's readings count
CONTROLLER_SHARE = 0.25  # of a tick: the user's controller's budget, beyond which the run holds
BRIDGE = 2.5  # periods between the identification's readings beyond which a gap is not bridged
CALIBRATION_LIMIT = 60.0  # s: a calibration touch that has not ended by then holds the run


@dataclasses.dataclass
class _Ticks:
    """The loop's timing, a tick at a time (ns): compute and lateness, deadlines missed, and commands
    sent later after their deadline than the drives' transport delay ``slack_ns``."""

    slack_ns: int
    compute: list = dataclasses.field(default_factory=list)
    lateness: list = dataclasses.field(default_factory=list)
    missed: int = 0
    late_at_drives: int = 0

    def count(self, deadline: int, wake: int, done: int, dt_ns: int) -> None:
        """One tick that woke at ``wake`` and sent at ``done``, due at ``deadline``."""
        self.compute.append(done - wake)
        self.lateness.append(wake - deadline)
        self.missed += done > deadline + dt_ns
        self.late_at_drives += done - deadline > self.slack_ns


class LabRuntime:
    """The lab run (see the module docstring).

    Args:
        config: A checked lab configuration (:func:`~rss_pin.hardware.config.lab_config`).
        log: The log folder (``RUN.parquet``; never overwritten).
        duration: Of the run phase [s] (``None``: the configuration's, else until stopped).
        out: Where lines for the operator go (``print``-like; ``None``: nowhere).
        view: A :class:`~rss_pin.viz.live.LiveView` given each tick's row.
        controller: The user's guidance and control (:mod:`~rss_pin.simulator.gnc`), called each
            tick of the run phase after the launch; default the docking configuration's
            ``controller``, else none. One that fails, or takes longer than a quarter of the tick,
            is a hold.
    """

    #: the ``pyspacemouse`` module, when ``operator.spacemouse`` names a side (``None``: imported then)
    spacemouse_module = None

    def __init__(self, config: dict, log, duration: float | None = None, out=print, view=None, controller=None):
        self.c = c = config
        self.view = view
        self.dt = 1.0 / c["rate"]
        self.dt_ns = int(round(1e9 / c["rate"]))
        self.duration = duration if duration is not None else c["duration"]
        self.out = out or (lambda *a, **k: None)
        self.layout = layout(c)
        self.docking = Docking({**c["docking"], "rate": c["rate"], "duration": 1.0}, lab=self.layout,
                               prepare=False, controller=controller)
        self._thrust = self.docking.thrust()
        self.axes = {}
        for s in SIDES:
            side = self.layout.side(s)
            P, d = side.platform, c["drives"][side.platform.name]
            self.axes[s] = Axes(P.name, side, *P.joint_limits,
                                  np.asarray(d["max_velocity"]), np.asarray(d["max_acceleration"]),
                                  np.asarray(d["max_jerk"]), np.asarray(d["max_following_error"]))
            self.docking.acceleration[s] = np.asarray(d["max_acceleration"])
            self.docking.jerk[s] = np.asarray(d["max_jerk"])
        self.fk = {s: PlateFK(self.layout.side(s).platform) for s in SIDES}
        # the way from the set-up's split to the run's, the plates still (Docking.split_path): made
        # here, before the schedule (600 ticks of inverse kinematics in a pause of it starved the
        # emulated lab's sensors beside a busy core)
        # (only a set-up that makes the touch moves back to the start and on along them)
        touches = c["start"] == "docking" and c["docking"]["compensation"] in LEARNS
        self.split_paths = {s: self.docking.split_path(s, self.dt, 0.5 * ax.vmax, 0.5 * ax.amax, 0.5 * ax.jmax)
                            for s, ax in self.axes.items()} if touches else {}
        # how long before it arrives a sensor's reading of the contact stands for (its filter's group
        # delay): as configured (the sensors' mean), else half a period (the mean over one)
        told = [c["sensors"][self.axes[s].name]["filter_delay"] for s in SIDES]
        self.docking.contact_delay = 0.5 * self.dt if None in told else float(np.mean(told))
        self.log_path = log
        self.holds: list[dict] = []
        self.reason = ""
        self._stop = None  # why the run is to end (a signal, a stop datagram, its duration)
        self.realtime = 0  # the SCHED_FIFO priority the loop runs at (0: normal), once run() knows it
        self.pause_s = 0.0  # a pause of the schedule to take after this tick (s)
        self._pausing = False  # (in _out_of_schedule's work)
        self._resume = False

    # -- set-up ----------------------------------------------------------------------------------
    def _open(self) -> None:
        c = self.c
        self.sensors = {s: RDTClient(self.axes[s].name, c["sensors"][self.axes[s].name]) for s in SIDES}
        self.drives = {s: DriveClient(self.axes[s].name, c["drives"][self.axes[s].name]) for s in SIDES}
        o = c["operator"]
        self.operator = {s: DatagramInput(o["host"], o[s]) for s in SIDES}
        self.control = DatagramInput(c["control"]["host"], c["control"]["port"])
        # which sockets have datagrams waiting, in one system call (_receive): a read of an empty
        # socket costs a system call and an exception, four a tick and seven a turn of the wait
        self._poller = select.poll()
        self._fds = {}  # file descriptor -> (what it is, its side)
        for kind, group in ((_SENSOR, self.sensors), (_DRIVE, self.drives), (_OPERATOR, self.operator)):
            for side, x in group.items():
                self._fds[x.sock.fileno()] = (kind, side)
        self._fds[self.control.sock.fileno()] = (_CONTROL, None)
        for fd in self._fds:
            self._poller.register(fd, select.POLLIN)
        self.op_wrench = {s: np.zeros(6) for s in SIDES}
        self.op_stream = {s: np.zeros(6) for s in SIDES}  # the latest of each side's UDP stream
        self.spacemouse = None
        if o["spacemouse"]["side"] is not None:
            from .spacemouse import SpaceMouseInput

            self.spacemouse = SpaceMouseInput(o["spacemouse"], self.spacemouse_module)
            self.out(f"operator input {o['spacemouse']['side']}: SpaceMouse", flush=True)

    def _close(self) -> None:
        if getattr(self, "spacemouse", None) is not None:
            self.spacemouse.close()
        for group in ("sensors", "drives", "operator"):
            for x in getattr(self, group, {}).values():
                x.close()
        if hasattr(self, "control"):
            self.control.close()

    def _connect(self) -> None:
        """Where the axes stand (drive feedback to disabled commands) and the sensors streaming."""
        for s, d in self.drives.items():
            ax = self.axes[s]
            zero = ax.side.counts((ax.lo + ax.hi) / 2)  # a disabled command's targets are not followed
            wait_for(f"the {ax.name} drives at {d.address[0]}:{d.address[1]}",
                     lambda d=d: d.poll() or d.feedback is not None, 2.0,
                     lambda d=d, z=zero: d.send(0, z, time.monotonic_ns()))
            ax.q = ax.side.joints(d.counts)
            bad = ax.check(ax.q, self.dt)
            if bad and "position" in bad:
                raise LabFault(f"the {ax.name} drives report {bad}")
            ax.v, ax.a = np.zeros(7), np.zeros(7)
        for r in self.sensors.values():
            wait_for(f"the {r.name} sensor at {r.address[0]}:{r.address[1]}",
                     lambda r=r: r.poll() or r.wrench is not None, 2.0, r.start, every=0.1)

    # -- signals and control ---------------------------------------------------------------------
    def _signal(self, signum, frame) -> None:
        self._stop = signal.Signals(signum).name

    def _control(self) -> None:
        words, self._control_rx = self._control_rx, []
        for data in words:
            word = data.strip().lower()
            if word == b"resume":
                self._resume = True
            elif word == b"stop":
                self._stop = self._stop or "a stop datagram"

    def _operator(self) -> str | None:
        o = self.c["operator"]
        for s in SIDES:
            received, self._operator_rx[s] = self._operator_rx[s], []
            for data in received:
                if len(data) != OPERATOR.size:
                    return f"operator input {s}: a datagram of {len(data)} bytes, expected {OPERATOR.size}"
                w = np.frombuffer(data, "<f8")
                if not np.isfinite(w).all():
                    return f"operator input {s}: not finite {w.tolist()}"
                if np.linalg.norm(w[:3]) > o["max_force"] or np.linalg.norm(w[3:]) > o["max_torque"]:
                    return (f"operator input {s}: |f| {np.linalg.norm(w[:3]):.4g} N, |tau| {np.linalg.norm(w[3:]):.4g}"
                            f" N m beyond {o['max_force']:g} N, {o['max_torque']:g} N m")
                self.op_stream[s] = w.copy()
            self.op_wrench[s] = self.op_stream[s]
        if self.spacemouse is not None:
            s = o["spacemouse"]["side"]
            w, why = self.spacemouse.wrench()
            if why:
                return f"operator input {s}: {why}"
            total = self.op_stream[s] + w  # the stream and the device together, within the same limits
            if np.linalg.norm(total[:3]) > o["max_force"] or np.linalg.norm(total[3:]) > o["max_torque"]:
                return (f"operator input {s}: stream + SpaceMouse |f| {np.linalg.norm(total[:3]):.4g} N, |tau| "
                        f"{np.linalg.norm(total[3:]):.4g} N m beyond {o['max_force']:g} N, {o['max_torque']:g} N m")
            self.op_wrench[s] = total
        return None

    # -- watchdogs -------------------------------------------------------------------------------
    def _watchdog(self) -> str | None:
        n = self.c["watchdog_ticks"]
        for s in SIDES:
            r, d, ax = self.sensors[s], self.drives[s], self.axes[s]
            if self.age_rdt[s] >= n:
                return f"sensor {r.name}: no sample for {self.age_rdt[s]} ticks"
            if r.status:
                return f"sensor {r.name}: RDT status 0x{r.status:08x}"
            k = r.at_range()
            if k >= 0:
                return f"sensor {r.name}: {_WRENCH[k]} {r.wrench[k]:.6g} at its range {r.range[k]:g}"
            if self.age_fb[s] >= n:
                return f"drive {ax.name}: no feedback for {self.age_fb[s]} ticks"
            fb = d.feedback
            if fb.flags & FAULT:
                return f"drive {ax.name}: reports a fault (status 0x{fb.flags:x})"
            if self.ferr_why[s]:  # (found as the feedback arrived: _receive)
                return self.ferr_why[s]
        return None

    def _late(self, late_ns: int) -> str | None:
        """Why a tick that woke ``late_ns`` after its deadline holds the run: later than
        ``lateness_ticks`` periods, the drives have run on along their last segment and then
        stopped on their own (the emulated ones after 5 periods), and what the sensors read is
        that stop -- a jolt of hundreds of newtons that the spacecraft would take as a push. A
        stopping or held run's ramp brings the platforms to rest whatever its lateness."""
        n = self.c["lateness_ticks"]
        if n is None or late_ns <= n * self.dt_ns or self.mode in (STOPPING, HELD):
            return None
        return (f"the loop: a tick woke {late_ns * 1e-6:.1f} ms late, beyond lateness_ticks {n} "
                f"({n * self.dt * 1e3:g} ms): the drives ran on along their last segment and stopped on their own")

    def _hold(self, reason: str, t: float, log: RunLogWriter) -> None:
        if self.mode in (STOPPING, HELD):
            return
        self.reason = reason
        self.mode = STOPPING
        self.ramps = {s: StopRamp(self.axes[s], self.dt) for s in SIDES}
        stop = reason.startswith("stop:")  # (an end the run was told, or reached: no hold)
        if not stop:
            self.holds.append({"t": t, "reason": reason})
        if self.t_first_run is None:  # held before the run began: its duration counts from here
            self.t_first_run = t
        log.event(t=t, event="stop" if stop else "hold", reason=reason)
        self.out(f"[{t:8.3f} s] {'stop' if stop else 'hold'}: {reason}", flush=True)

    # -- the run's phases ------------------------------------------------------------------------
    def _start_move(self) -> None:
        """A jerk-limited move of both platforms to the docking's start pose (or none), the
        hexapods at neutral; after the calibration touch, then on to where the run's allocation
        rests, the plates still (:meth:`~rss_pin.simulator.loop.Docking.split_path`)."""
        from ruckig import InputParameter, OutputParameter, Ruckig

        d = self.docking
        self.moves = {}
        # the hexapods at neutral for the set-up; back from the touch, then on to the split where
        # the run's allocation rests (Docking.run_start) along a path that keeps the plate still (a
        # move in joint space between the two swept it towards the target)
        paths = self.split_paths if self.calibrated else {}
        for s in SIDES:
            ax = self.axes[s]
            then = paths.get(s, np.zeros((0, 7)))  # joints to follow, a tick each, once at the target
            if self.c["start"] == "docking":
                target = d.start_joints(s, run=False)
            else:
                target = ax.q.copy()
            r, i, o = Ruckig(7, self.dt), InputParameter(7), OutputParameter(7)
            # from the axes' state as commanded: a move that follows a motion (the calibration touch's
            # end, whose allocation still moves the aux under a still plate) continues it smoothly
            i.current_position, i.current_velocity, i.current_acceleration = ax.q.tolist(), ax.v.tolist(), ax.a.tolist()
            i.target_position, i.target_velocity, i.target_acceleration = target.tolist(), [0.0] * 7, [0.0] * 7
            # a gentle move: half the limits
            i.max_velocity = (0.5 * ax.vmax).tolist()
            i.max_acceleration, i.max_jerk = (0.5 * ax.amax).tolist(), (0.5 * ax.jmax).tolist()
            self.moves[s] = [r, i, o, False, target, list(then)]
        self.mode = MOVE
        # where the move ends, the tare stays (a resume's move: its tick's time out of the schedule)
        self._out_of_schedule(lambda: self._prepare_run({s: m[5][-1] if m[5] else m[4]
                                                         for s, m in self.moves.items()}))

    def _move_step(self, s: str) -> np.ndarray:
        from ruckig import Result

        m = self.moves[s]
        r, i, o, done, target, then = m
        if done:
            return (then[-1] if then else target).copy()
        if m[4] is None:  # (at the target: the path on, a tick each)
            q = then.pop(0)
            if not then:  # (its end: held from here)
                m[3], m[5] = True, [q]
            return q.copy()
        res = r.update(i, o)
        if res == Result.Finished:
            if then:
                m[4] = None
            else:
                m[3] = True
            return target.copy()  # (ruckig's last position is the target to its precision: no jump)
        if res != Result.Working:
            raise LabFault(f"the move to the start pose: ruckig {res}")
        o.pass_to_input(i)
        return np.asarray(o.new_position)

    def _begin(self, t: float) -> None:
        """The set-up's first phase: the identification program where the platforms stand (far
        from each other: the program swings the hardware by tens of centimetres), or the move."""
        if self.docking.config["payload"] == "identified" and not self.identified:
            self._start_identify(t)
        else:
            self._start_move()

    def _start_identify(self, t: float) -> None:
        """The excitation program of :func:`~rss_pin.zerog.synthetic.dynamic_program` on both
        platforms at once (a multi-sine in all six axes, ramped in and out, within the legs' speed
        limits; the aux axes stay), its joints computed ahead; every tick's feedback pose and
        reading kept for the fit."""
        from ..platform.kinematics import leg_lengths_batch
        from ..zerog.synthetic import dynamic_program

        dur = self.c["identify_duration"]
        n = int(round(dur / self.dt))
        times = (np.arange(n) + 1) * self.dt
        self.id_plan, self.id_t0, self.id_k = {}, t, 0
        self.id_rows = {s: [] for s in SIDES}

        def plan():  # (planning compiles the batch kernels once)
            for s in SIDES:
                ax = self.axes[s]
                _, _, (pc, Rc) = dynamic_program(ax.side.platform, dur).poses(times)
                legs = leg_lengths_batch(ax.side.platform, pc, Rc)
                self.id_plan[s] = np.column_stack([np.full(n, ax.q[0]), legs])

        self._out_of_schedule(plan)
        self.mode = IDENTIFY
        self.out(f"[{t:8.3f} s] identifying the mounted hardware: a {dur:g} s excitation program", flush=True)

    def _identify_step(self, t: float, log) -> dict:
        k = self.id_k
        for s in SIDES:  # this tick's reading at the pose the feedback gives, at the drive's time
            t_fb = (self.drives[s].feedback.time_ns - self._t0_ns) * 1e-9  # (the loop's clock: the drives keep it)
            if t_fb < self.id_t0:  # the positions of before the program (a drive that has not answered it yet)
                continue
            T = self.fk[s](self.fb_q[s])
            self.id_rows[s].append((t_fb, T.translation.copy(), T.rotation.copy(), self.sensors[s].wrench.copy()))
        if k >= len(self.id_plan["chaser"]):
            try:
                self._finish_identify(t, log)
            except RssPinError as exc:  # the data cannot support a fit: hold, say why
                self._hold(f"identification: {exc}", t, log)
            return {s: self.axes[s].q.copy() for s in SIDES}
        self.id_k += 1
        return {s: self.id_plan[s][k] for s in SIDES}

    def _finish_identify(self, t: float, log) -> None:
        """The consistent fit of each side's log: its hardware and its sensor's biases replace
        the layout's and the tare (a fit the data cannot support raises, and the run holds)."""
        from ..zerog.identification import identify_log
        from ..zerog.synthetic import SensorLog

        out = {}

        def fit():  # (seconds of work)
            for s in SIDES:
                tt, pos, quat, F, measured = _on_the_schedule(self.id_rows[s], self.dt)
                side = self.layout.side(s)
                res = identify_log(SensorLog(tt, pos, quat, F), side.platform.sensor_placement, "consistent",
                                   mask=measured, reject=self.c["identify_reject"])
                self.docking.hardware[s] = res.payload
                self.docking.bias[s] = np.concatenate([res.force_bias, res.torque_bias])
                true = side.hardware
                out[s] = {"mass": float(res.payload.mass), "mass_layout": float(true.mass),
                          "com": res.payload.com.tolist(), "com_layout": np.asarray(true.com).tolist(),
                          "force_bias": res.force_bias.tolist(), "torque_bias": res.torque_bias.tolist(),
                          "samples": len(tt), "bridged": int((~measured).sum()),
                          "rejected": res.diagnostics["rejected"]}
            self.identification = out
            self.identified = self.tared = True
            self._start_move()  # then to the docking start: nothing within reach of the program moved there

        self._out_of_schedule(fit)  # the fits and the run's loop built, out of the schedule
        log.event(t=t, event="identified", **out)
        self.out(f"[{t:8.3f} s] identified: " + "; ".join(
            f"{self.axes[s].name} {out[s]['mass']:.2f} kg (layout {out[s]['mass_layout']:.2f}; "
            f"{out[s]['rejected'] + out[s]['bridged']} of {out[s]['samples']} samples left out)" for s in SIDES)
            + f" ({self.pause_s:.1f} s)", flush=True)

    def _start_tare(self) -> None:
        from ..zerog.payload import FastCompensator

        self.mode = TARE
        self.tare_acc = {s: np.zeros(6) for s in SIDES}
        self.tare_n = 0
        self.tare_comps = {s: FastCompensator(self.docking.hardware[s], self.layout.side(s).platform.sensor_placement)
                           for s in SIDES}

    def _start_probe(self, t: float) -> None:
        """The lab's response measured where the platforms stand (:class:`~rss_pin.simulator.response.Probe`:
        a multisine of every axis, under half a millimetre a component)."""
        from ..simulator.response import Probe

        self.probe = Probe({s: self.axes[s].q.copy() for s in SIDES}, self.c["rate"], seed=self.docking.config["seed"],
                           acceleration={s: self.axes[s].amax for s in SIDES})
        self.mode = PROBE
        self.out(f"[{t:8.3f} s] measuring the drives' response: a {len(self.probe.offsets) * self.dt:.1f} s probe",
                 flush=True)

    def _probe_step(self, t: float, log) -> dict:
        for s in SIDES:  # the feedback at the drive's time
            self.probe.record(s, (self.drives[s].feedback.time_ns - self._t0_ns) * 1e-9, self.fb_q[s])
            self.probe.record_wrench(s, t, self.sensors[s].wrench)  # (the inertia is timed by the ticks)
        q = self.probe.command(t + self.dt)
        if q is not None:
            return q
        d = self.docking
        found = {}

        def fit():  # (a second of work)
            found.update(self.probe.fit(d.config["delay_known"]))
            # a response that is no model of the lab raises here (unless accept_response)
            # (the contact's delay stays the configured one: over the network the probe's timing of
            # the readings, their arrival against the ticks, does not resolve it to a millisecond)
            d.take_response(dict(found), self.probe.sensor_delays(found, self.layout, d.hardware),
                            d.contact_delay)

        try:
            self._out_of_schedule(fit)
        except RssPinError as exc:
            self._hold(f"the drives' response: {exc}", t, log)
            return {s: self.axes[s].q.copy() for s in SIDES}
        log.event(t=t, event="response", sensor_delay=d.sensor_delay, contact_delay=d.contact_delay,
                  problems=d.response_problems, **{s: found[s].as_dict() for s in SIDES})
        for s in SIDES:
            self.out(f"[{t:8.3f} s] the {self.axes[s].name}'s response: {d.responses[s].describe()}", flush=True)
        self.out(f"[{t:8.3f} s] the sensors' delay {d.sensor_delay * 1e3:.2f} ms, the contact's "
                 f"{d.contact_delay * 1e3:.2f} ms"
                 + "".join(f"; accepted: {p}" for p in d.response_problems), flush=True)
        self._start_calibrate(t)
        return {s: self.axes[s].q.copy() for s in SIDES}

    def _start_calibrate(self, t: float) -> None:
        """The calibration touch (:class:`~rss_pin.simulator.calibration.CalibrationTouch`) from the
        docking start, its loop parts built for the measured response."""
        from ..simulator.calibration import CalibrationTouch, touch_strategy

        d = self.docking
        built = {}

        def build():
            d.start_from({s: self.axes[s].q for s in SIDES})  # (where the touch starts: the platforms' joints)
            runs = d.new_runs(d.new_bodies(False), d.new_compensators(), touch_strategy())
            _history_at_rest(runs, t, self.dt)
            built["touch"] = CalibrationTouch(d, runs)

        self._out_of_schedule(build)
        self.touch = built["touch"]
        self.mode = CALIBRATE
        self.touch_t0 = t
        self.out(f"[{t:8.3f} s] the calibration touch", flush=True)

    def _calibrate_step(self, t: float, log) -> dict:
        smp = self._sample(t)
        try:
            q = self.touch.step(smp, t)
        except RssPinError as exc:
            self._hold(f"calibration touch: {exc}", t, log)
            return {s: self.axes[s].q.copy() for s in SIDES}
        if q is not None:
            if t - self.touch_t0 > CALIBRATION_LIMIT:
                self._hold(f"calibration touch: no end in {CALIBRATION_LIMIT:g} s", t, log)
                return {s: self.axes[s].q.copy() for s in SIDES}
            return q
        d = self.docking

        def choose():  # (the law's choice fits tens of models: out of the schedule, like the probe's fit)
            d.calibration = self.touch.result()

        self._out_of_schedule(choose)
        if d.calibration["failure"]:  # backed off and at rest: the docking never starts on it
            log.event(t=t, event="calibration failed", **d.calibration)
            self._hold(f"calibration touch: {d.calibration['failure']}", t, log)
            return {s: self.axes[s].q.copy() for s in SIDES}
        self.calibrated = True
        log.event(t=t, event="calibrated", **d.calibration)
        self.out(f"[{t:8.3f} s] calibrated: stiffness {d.calibration['stiffness']:.4g}, damping "
                 f"{d.calibration['damping']:.4g}, law {d.calibration['law']} ({d.calibration['samples']} samples)",
                 flush=True)
        self._start_move()  # back to the docking start, from the axes' motion (the allocation may move them yet)
        return {s: self._move_step(s) for s in SIDES}

    def _tare_step(self) -> None:
        d, comps = self.docking, self.tare_comps
        if self.identified or self.calibrated:  # the biases are known: rest for as long, then run
            self.tare_n += 1
            self.tared = self.tare_n >= self.c["tare_samples"]
            return
        self.tare_n += 1
        settle = int(round(TARE_SETTLE * self.c["rate"]))
        if self.tare_n <= settle:  # the platforms come to rest first: the drives' last transients out
            return
        for s in SIDES:
            T = self.fk[s](self.fb_q[s])
            self.tare_acc[s] += self.sensors[s].wrench - comps[s].dynamic_wrench(T.rotation, np.zeros(6), np.zeros(6))
        if self.tare_n - settle >= self.c["tare_samples"]:
            d.bias = {s: self.tare_acc[s] / self.c["tare_samples"] for s in SIDES}
            self.tared = True

    def _prepare_run(self, q: dict) -> None:
        """The run's loop for the platforms at the joints ``q`` -- the spacecraft at rest there,
        controllers from there -- built where the move to them begins (before the loop's schedule,
        or in the pause of the identification's fit), and after a hold where the platforms have
        come to rest (in a pause of the schedule of its own: :meth:`_out_of_schedule`), so that no
        tick spends its period on it (building it takes 5-20 ms: missed deadlines at 250 Hz). The
        tare's biases reach its compensators at the run's start."""
        d = self.docking
        d.start_from(q)
        self._prepared = ({s: np.array(q[s], float) for s in SIDES}, RunLoop(d, d.new_bodies(False)))

    def _start_run(self, t: float) -> None:
        """The run from where the platforms stand: its loop (:meth:`_prepare_run`, built again if
        they moved since) with the tare's biases, and the commanded history at rest."""
        d = self.docking
        if self._prepared is None or any(not np.array_equal(self._prepared[0][s], self.axes[s].q) for s in SIDES):
            # (a resume from a hold whose platforms moved after its loop was built at rest: where they stand)
            self._out_of_schedule(lambda: self._prepare_run({s: self.axes[s].q for s in SIDES}))
        self.loop, self._prepared = self._prepared[1], None
        for s, r in self.loop.runs.items():
            r.comp.bias[:] = d.bias[s]  # the tare's (or the fit's)
        self.v0 = {s: np.asarray(d.config[s]["velocity"], float) for s in SIDES}
        _history_at_rest(self.loop.runs, t, self.dt)
        self.t_run0 = t
        if self.t_first_run is None:
            self.t_first_run = t
        self.mode = RUN

    def _launch(self, t: float) -> dict:
        """The wrench on each spacecraft at ``t`` beside the sensed one: the operators', and during
        the launch what gives them their configured twists over LAUNCH s."""
        if t - self.t_run0 >= LAUNCH:
            return self.op_wrench  # (the loop adds it into a new array: the operators' stay as they are)
        out = {}
        for s, b in self.loop.bodies.items():
            v0, w = self.v0[s], np.empty(6)
            w[:3] = b.mass * v0[:3] / LAUNCH
            w[3:] = b.R @ (b.inertia @ (b.R.T @ v0[3:])) / LAUNCH
            out[s] = w + self.op_wrench[s]
        return out

    def _warm(self) -> None:
        """Each path of the loop once, on a throwaway copy of it: a path's first call in a process
        costs more than the next (its lazy imports, such as ruckig's for the stop ramp, and NumPy's
        and Pinocchio's first calls), a fraction of a millisecond that at 1 kHz is a whole tick."""
        from ..zerog.payload import FastCompensator

        c, dt = self.c, self.dt
        d = Docking({**c["docking"], "rate": c["rate"], "duration": 1.0}, lab=self.layout, prepare=False)
        d.acceleration, d.jerk = self.docking.acceleration, self.docking.jerk
        loop = RunLoop(d, d.new_bodies(False))
        counts = {}
        for s in loop.runs:
            side = self.layout.side(s)
            counts[s] = side.counts(d.start_joints(s))
            FastCompensator(d.hardware[s], side.platform.sensor_placement).dynamic_wrench(
                np.eye(3), np.zeros(6), np.zeros(6))
        _history_at_rest(loop.runs, 0.0, dt)
        row = np.zeros(len(COLUMNS))
        for k in range(3):
            W = loop.sense(Sample(k * dt, {s: np.zeros(6) for s in SIDES}, counts), k * dt, row)
            loop.advance(W, row, {s: np.zeros(6) for s in SIDES})
            loop.allocate((k + 1) * dt, row)
        # a sample the loop's screen drops (a reading not finite): the sense's calls one by one
        loop.sense(Sample(3 * dt, {s: np.full(6, np.nan) for s in SIDES}, counts), 3 * dt, row)
        ax = dataclasses.replace(self.axes["chaser"], v=np.zeros(7), a=np.zeros(7))  # (a stream of its own)
        ax.q = d.start_joints("chaser")
        ax.accept(StopRamp(ax, dt).step(ax), dt, dt)
        # the tare's and the run's start's forward kinematics of the feedback, the watchdog's following error
        PlateFK(ax.side.platform)(ax.q)
        ax.following(ax.q, dt)
        _k.quaternion_wxyz(np.eye(3), np.empty(4))  # the controller hook's spacecraft states

    # -- the loop --------------------------------------------------------------------------------
    def run(self) -> dict:
        """Set up, move, tare, run and stop.

        Returns:
            The run's summary of timing, holds, biases, streams and docking figures (also in the log).

        Raises:
            LabFault: The lab could not be reached, or failed during the set-up (no log is left).
        """
        c = self.c
        main = threading.current_thread() is threading.main_thread()
        old = {}
        if main:
            for sig in (signal.SIGINT, signal.SIGTERM):
                old[sig] = signal.signal(sig, self._signal)
        log = None
        # what the system grants, for the loop (the set-up runs at normal priority: _normal_priority)
        realtime = self.realtime = c["realtime"] if set_realtime(c["realtime"], self.out) else 0
        allowed = sorted(os.sched_getaffinity(0))
        cpus = set_affinity(c["cpus"], self.out)  # the loop's (granted, or None)
        # the log's writer runs on the process's other CPUs (all of them, if the loop has every one)
        writer_cpus = None if cpus is None else ([x for x in allowed if x not in cpus] or allowed)
        meta = {"config": c, "columns": LAB_COLUMNS, "modes": MODES, "rate": c["rate"], "realtime": realtime,
                "cpus": cpus}
        began = False
        try:
            # the log's writer starts first (a log that exists is refused before anything moves), and
            # its interpreter sets itself up on its CPUs while this one connects and warms up
            with self._normal_priority():
                log = RunLogWriter(self.log_path, LAB_COLUMNS, meta, max(1, int(c["log"]["flush"] * c["rate"])),
                                   cpus=writer_cpus, wait=False)
                self._open()
                self._connect()
                self._warm()
                log.wait_ready()
            for x in (*self.sensors.values(), *self.drives.values()):
                x.poll()
                x.reset_counts()  # what queued while warming up is not the loop's
            self.out(f"lab run: {c['rate']:g} Hz, log {self.log_path}", flush=True)
            began = True
            summary = self._loop(log)
        finally:
            try:
                self._final_hold()
            finally:
                self._close()
                if log is not None and not began:  # (a set-up that failed leaves no log)
                    log.discard()
                if main:
                    for sig, h in old.items():
                        signal.signal(sig, h)
        log.close()  # (every part written: the docking's figures are read back from them)
        summary["docking"] = docking_figures(self.log_path, self.docking)
        log.write_summary(summary)
        dock = summary["docking"] or {}
        if dock.get("restitution") is not None:
            self.out(f"docking: e {dock['restitution']:.4f} (ideal {dock['restitution_ideal'] or float('nan'):.4f}), "
                     f"impulse apart {dock['impulse_apart']:.1%}"
                     + ("" if dock["valid"] else f"; VOID: {dock['invalid_reason']}"), flush=True)
        return summary

    @contextlib.contextmanager
    def _normal_priority(self):
        """Work of seconds -- the set-up, the identification's fit -- at normal priority, then the
        granted one again: under SCHED_FIFO it would use up the kernel's real-time share
        (``sched_rt_runtime_us``, 0.95 s a second) and the kernel would throttle the ticks after it
        (its first ticks then wake tens of milliseconds late)."""
        if not self.realtime:
            yield
            return
        set_normal()
        try:
            yield
        finally:
            set_realtime(self.realtime)

    def _out_of_schedule(self, work) -> None:
        """``work()`` -- the identification's planning and fit, building a run's loop (5-20 ms) --
        where the platforms stand at rest, as a pause of the schedule: at normal priority, and the
        ticks after it keep their period from its end, where they would have woken late by its time
        and run back to back (the drives' catch-up after such late ticks can hold the run on a
        following error). Within another's work (the fit's move), part of that pause."""
        if self._pausing:
            work()
            return
        t0 = time.monotonic()
        self._pausing = True
        try:
            with self._normal_priority():
                work()
        finally:
            self._pausing = False
        self.pause_s += time.monotonic() - t0

    def _final_hold(self) -> None:
        for s, d in getattr(self, "drives", {}).items():
            ax = self.axes[s]
            if ax.q is not None:
                d.send(ENABLE | HOLD, ax.side.counts(ax.q), time.monotonic_ns() + self.dt_ns)

    def _loop(self, log: RunLogWriter) -> dict:
        """The schedule: a tick a period, each in named steps (wait, read, age the streams, check,
        tick, send, account), until a hold with a stop ends it; returns the summary."""
        self._start_schedule()
        restore = hold_collections(collect=True)  # no collection pauses a tick (rss_pin._gc)
        # another thread (the SpaceMouse's reader) gives the GIL back within 0.1 ms, not Python's 5 ms
        switch = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL)
        for x in (*self.sensors.values(), *self.drives.values()):
            x.poll()  # what queued during the set-up
        self.fb_q = {s: self.axes[s].side.joints(self.drives[s].counts) for s in SIDES}
        t0 = self._t0_ns = time.monotonic_ns()
        self.new_rdt = {s: t0 for s in SIDES}
        # a command sent later than this after its tick's deadline reaches the drives after they
        # began the segment towards it (its target is due one period on, followed after the delay)
        ticks = _Ticks(int(round(self.docking.delay * 1e9)))
        k = 0
        while True:
            deadline = self._t0_ns + k * self.dt_ns
            waited = self._wait(deadline)
            wake = time.monotonic_ns()
            self._receive(wake, not waited)  # (the sensors' and drives' that came in since; all, after no wait)
            t = (deadline - self._t0_ns) * 1e-9
            self._age(wake)
            self._control()
            row = log.row()
            self._check(t, wake - deadline, log)
            commands = self._tick(t, row, log)
            self._send(commands, deadline)
            self._account(row, t, commands, deadline, wake, time.monotonic_ns(), ticks)
            ended = self._ended(t)
            if ended:
                break
            self._between_ticks()
            # a tick late by a period or more is not skipped: the next runs at once, and its targets
            # keep their due times (the drives' transport delay is the slack; skipping a tick would
            # stretch a segment of the command stream and break its acceleration limit)
            k += 1
        restore()
        sys.setswitchinterval(switch)
        return self._summary(ticks, ended, t, log)

    def _start_schedule(self) -> None:
        """The loop's state before its first tick: the streams' ages, the phases done, the wait."""
        self._spin = self.c["wait"] == "spin"
        # hybrid: sleep until this close to the deadline, then spin (a vCPU woken only at the deadline
        # runs the tick's first hundreds of us slower)
        self._wake_early = int(HYBRID_SPIN * 1e9) if self.c["wait"] == "hybrid" else 0
        self.age_rdt = {s: 0 for s in SIDES}
        self.age_fb = {s: 0 for s in SIDES}
        self.ferr = {s: 0.0 for s in SIDES}
        self.ferr_why = {s: None for s in SIDES}  # a newer feedback's following error beyond its limit
        self.tared = self.identified = self.calibrated = False
        self._sensed = False  # whether this tick's row has the state the loop's sense logged
        self.identification = {}
        self.loop = None
        self._prepared = None  # (the joints, the run's loop there): built where the move to them begins
        self._build_at_rest = False  # (held, tared: the loop a resume takes, to build after this tick)
        self._begin(0.0)
        self.pause_s = 0.0  # (the set-up's work comes before the schedule: no pause of it)
        self._socks = list(self._fds)  # (the sockets' file descriptors, as _open registered them for the poll)
        self._operator_rx, self._control_rx = {s: [] for s in SIDES}, []
        self.t_first_run = None

    def _wait(self, deadline: int) -> bool:
        """Until the ``deadline`` (ns), read the datagrams as they arrive (waking in select, or
        spinning), so that the tick finds them read; whether there was time left to wait."""
        waited = deadline > time.monotonic_ns()
        if not self._spin:
            sleep_until = deadline - self._wake_early
            while (left := sleep_until - time.monotonic_ns()) > 0:
                if select.select(self._socks, (), (), left * 1e-9)[0]:
                    self._receive(time.monotonic_ns(), True)
        while (now := time.monotonic_ns()) < deadline:
            self._receive(now, True)
        return waited

    def _age(self, wake: int) -> None:
        """The streams' ages at ``wake`` (ns).

        A sensor's: periods of wall time since its newest sample arrived (a tick run late, back to
        back with the next, does not age it). A drive's: whole periods the oldest command it has
        not answered has waited (a loop that stalls sends nothing, so it does not age its drives,
        and a burst of late ticks back to back does not either).
        """
        dt_ns = self.dt_ns
        for s in SIDES:
            self.age_rdt[s] = (wake - self.new_rdt[s]) // dt_ns
            self.age_fb[s] = self.drives[s].waiting_ns(wake) // dt_ns

    def _check(self, t: float, late_ns: int, log) -> None:
        """The tick's holds (the operators, the watchdogs, a late wake, a stop) and an operator's
        resume, before the tick."""
        why = self._operator() or self._watchdog() or self._late(late_ns)
        for s in SIDES:
            self.ferr_why[s] = None  # (each feedback's once: the watchdog has seen it)
        if why:
            self._hold(why, t, log)
        if self._stop and self.mode not in (STOPPING, HELD):
            self._hold(f"stop: {self._stop}", t, log)
        if not self._resume:
            return
        self._resume = False
        if self.mode == HELD and not why and not self._stop:
            log.event(t=t, event="resume", after=self.reason)
            self.out(f"[{t:8.3f} s] resume (after: {self.reason})", flush=True)
            self.reason = ""
            if self.tared:
                self._start_run(t)
            else:
                self._begin(t)
        elif self.mode == HELD:
            self.out(f"[{t:8.3f} s] resume refused: {why or self._stop}", flush=True)
        elif self.mode == STOPPING:
            self.out(f"[{t:8.3f} s] resume refused: the platforms are still stopping", flush=True)

    def _send(self, commands: dict, deadline: int) -> None:
        """Each side's command into its stream (its counts from there), sent, due a period on."""
        due = deadline + self.dt_ns
        flags = ENABLE | (HOLD if self.mode == HELD else 0)
        for s in SIDES:
            self.drives[s].send(flags, self.axes[s].accept(commands[s], due * 1e-9, self.dt), due)

    def _account(self, row, t: float, commands: dict, deadline: int, wake: int, done: int, ticks: _Ticks) -> None:
        """The tick's row completed and pushed to the view, and its timing counted (ns)."""
        self._fill(row, t, commands)
        self._sensed = False
        row[LCOL["compute"]] = (done - wake) * 1e-9
        row[LCOL["lateness"]] = (wake - deadline) * 1e-9
        row[LCOL["missed"]] = float(done > deadline + self.dt_ns)
        if self.view is not None:
            self.view.push(row)
        ticks.count(deadline, wake, done, self.dt_ns)

    def _ended(self, t: float) -> str | None:
        """Why the run ends after this tick (held, with a stop), or ``None``.

        The duration counts from the run's start (or a hold before it), in any mode: a hold does not
        extend it.
        """
        if self.t_first_run is not None and self.duration is not None and not self._stop \
                and t - self.t_first_run >= self.duration - 1e-9:
            self._stop = "end of run"
        return self._stop if self.mode == HELD and self._stop else None

    def _between_ticks(self) -> None:
        """The work that waits for the end of a tick: the loop a resume takes, and a pause's new schedule."""
        if self._build_at_rest:  # held: the loop a resume takes, built where the platforms stand
            self._build_at_rest = False
            self._out_of_schedule(lambda: self._prepare_run({s: self.axes[s].q for s in SIDES}))
        if self.pause_s:  # a deliberate pause (_out_of_schedule): the schedule and the streams' ages start again
            # after what queued meanwhile is read (the sensors' hundreds of samples: read in the
            # tick, they would make it late)
            t_read = time.monotonic()
            self._receive(time.monotonic_ns(), True)
            self.pause_s += time.monotonic() - t_read
            self._t0_ns += int(math.ceil(self.pause_s / self.dt)) * self.dt_ns
            self.new_rdt = {s: time.monotonic_ns() for s in SIDES}
            self.pause_s = 0.0

    def _summary(self, ticks: _Ticks, ended: str | None, t: float, log) -> dict:
        """The run's summary (timing, holds, biases, streams), logged and told to the operator."""
        comp = np.asarray(ticks.compute) * 1e-3
        late = np.asarray(ticks.lateness) * 1e-3
        fault = None if self.reason.startswith("stop:") else self.reason  # the hold it ended in
        summary = {"ticks": len(ticks.compute), "ended": ended, "fault": fault, "holds": self.holds,
                   "rate": self.c["rate"],
                   "compute_median_us": float(np.median(comp)), "compute_p99_us": float(np.percentile(comp, 99)),
                   "lateness_median_us": float(np.median(late)), "lateness_p99_us": float(np.percentile(late, 99)),
                   "lateness_max_us": float(late.max()), "missed_deadlines": int(ticks.missed),
                   "commands_late_at_drives": int(ticks.late_at_drives),
                   "bias": {s: self.docking.bias[s].tolist() for s in SIDES},
                   "identification": self.identification,
                   "streams": {self.axes[s].name: {
                       "rdt_received": self.sensors[s].received, "rdt_lost": self.sensors[s].lost,
                       "rdt_stale": self.sensors[s].stale, "rdt_bad_size": self.sensors[s].bad_size,
                       "feedback_received": self.drives[s].received, "feedback_bad": self.drives[s].bad,
                       "feedback_stale": self.drives[s].stale} for s in SIDES}}
        with_units(summary, units.LAB)
        log.event(t=t, event="end", reason=ended)
        self.out(f"lab run ended ({ended}): {summary['ticks']} ticks, compute median "
                 f"{summary['compute_median_us']:.0f} us p99 {summary['compute_p99_us']:.0f} us, "
                 f"{ticks.missed} missed deadlines, {ticks.late_at_drives} commands past the drives' "
                 f"{ticks.slack_ns * 1e-6:g} ms delay (the latest tick woke {summary['lateness_max_us'] * 1e-3:.1f} "
                 f"ms late), {len(self.holds)} holds", flush=True)
        return summary

    def _receive(self, now: int, waiting: bool = False) -> None:
        """Read every datagram the sensors and the drives have sent (from the sockets that one
        ``poll`` finds readable: the others are not read at all): the arrival time (``now``, ns)
        of a sensor's newer sample; a drive's newer feedback, its joints (converted once: for the
        identification, the log) and its following error against the commanded stream at the
        feedback's time less the transport delay (the watchdog's, at the next tick). ``waiting``
        (between ticks): the operators' and the control socket's datagrams too, kept for the next
        tick (one that arrives in the last microseconds before it waits for the one after: a
        human's input, no sensor's)."""
        for fd, _ in self._poller.poll(0):  # (the sockets with datagrams waiting, or an error to read)
            kind, s = self._fds[fd]
            if kind == _SENSOR:
                if self.sensors[s].poll():
                    self.new_rdt[s] = now
                continue
            if kind != _DRIVE:
                if waiting:
                    if kind == _OPERATOR:
                        self._operator_rx[s] += self.operator[s].poll()
                    else:
                        self._control_rx += self.control.poll()
                continue
            d = self.drives[s]
            if d.poll():
                ax = self.axes[s]
                self.fb_q[s] = q = ax.side.joints(d.counts)
                e = ax.following(q, d.feedback.time_ns * 1e-9 - self.docking.delay)
                if e is not None:
                    self.ferr[s], k, want = e
                    if k >= 0 and not self.ferr_why[s]:
                        self.ferr_why[s] = (f"drive {ax.name}: following error {abs(q[k] - want[k]):.4g} on "
                                            f"{_AXES[k]} beyond {ax.ferr[k]:g}")

    def _tick(self, t: float, row, log) -> dict:
        """This tick's joints for each side, by mode (see the module docstring)."""
        dt = self.dt
        if self.mode == MOVE:
            q = {s: self._move_step(s) for s in SIDES}
            if all(m[3] for m in self.moves.values()):
                self._start_tare()  # (identified: only a settling at rest, the fit's biases kept)
            return self._gated(q, t, log)
        if self.mode == IDENTIFY:
            return self._gated(self._identify_step(t, log), t, log)
        if self.mode == TARE:
            self._tare_step()
            if self.tared and not (self.identified or self.calibrated):
                log.event(t=t, event="tare", bias={s: self.docking.bias[s].tolist() for s in SIDES})
                self.out(f"[{t:8.3f} s] tared: " + "; ".join(
                    f"{self.axes[s].name} {np.round(self.docking.bias[s], 3).tolist()}" for s in SIDES), flush=True)
            if self.tared:
                if self.docking.config["compensation"] in LEARNS and not self.calibrated:
                    self._start_probe(t)
                else:
                    self._start_run(t)
            return {s: self.axes[s].q.copy() for s in SIDES}
        if self.mode == PROBE:
            return self._gated(self._probe_step(t, log), t, log)
        if self.mode == CALIBRATE:
            return self._gated(self._calibrate_step(t, log), t, log)
        if self.mode == RUN:
            smp = self._sample(t)
            try:
                W = self.loop.sense(smp, t, row)
                self._sensed = True  # (the row has the spacecraft's state at t: before the tick's step)
                over = self._overloaded()
                if not over:
                    extra = self._launch(t)
                    if self.docking.controller is not None and t - self.t_run0 >= LAUNCH:
                        # (the launch gives the spacecraft their configured twists; the controller flies from there)
                        extra, over = self._controlled(t, W, extra, row)
                    elif self._thrust is not None:
                        extra = {s: extra[s] + self._thrust[s] for s in SIDES}
                if not over:
                    self.loop.advance(W, row, extra)
                    q = self.loop.allocate(t + dt, row)
            except RssPinError as exc:
                self._hold(f"allocation: {exc}", t, log)
            else:
                if not over:
                    return self._gated(q, t, log)
                self._hold(over, t, log)  # (the legs' forces are the sensed tick's: the ramp starts now)
        # stopping or held
        q = {s: self.ramps[s].step(self.axes[s]) for s in SIDES}
        if self.mode == STOPPING and all(r.done for r in self.ramps.values()):
            self.mode = HELD
            self._build_at_rest = self.tared  # (a resume then starts the run from here)
            log.event(t=t, event="held", reason=self.reason)
            self.out(f"[{t:8.3f} s] held, the platforms at rest ({self.reason})", flush=True)
        for s in SIDES:
            if self.axes[s].check(q[s], dt):  # a ramp's step the gate refuses: brake at the limit instead
                q[s] = self.axes[s].brake(dt)
        return q

    def _sample(self, t: float) -> Sample:
        """Each sensor's newest wrench and each drive's newest counts at the tick ``t``, with their
        own times on the loop's clock (each side's mean): the drives' stamps, and when the sensors'
        readings arrived. A tick reads feedback about a period old (the answer to the last tick's
        command), and the loop pairs each force with the penetration of its own time."""
        # (each is an array of its own: a newer sample is a new array, never written into)
        stamps = [d.feedback.time_ns for d in self.drives.values() if d.feedback is not None]
        read = (sum(stamps) / len(stamps) - self._t0_ns) * 1e-9 if len(stamps) == len(SIDES) else None
        force = sum((self.new_rdt[s] - self._t0_ns) * 1e-9 for s in SIDES) / len(SIDES)
        return Sample(t, {s: self.sensors[s].wrench for s in SIDES}, {s: self.drives[s].counts for s in SIDES},
                      feedback_time=read, wrench_time=min(force, t))

    def _controlled(self, t: float, W: dict, extra: dict, row) -> tuple[dict, str | None]:
        """The user's controller's wrenches added to ``extra`` (:meth:`~rss_pin.simulator.loop.Docking._control`),
        and why the run must hold instead (it failed, or took longer than :data:`CONTROLLER_SHARE` of
        the tick), or ``None``."""
        t0 = time.perf_counter()
        try:
            ctl = self.docking._control(t, self.loop, W, self._thrust, row)
        except ControllerError as exc:
            return extra, f"controller: {exc.reason}"
        took = time.perf_counter() - t0
        if took > CONTROLLER_SHARE * self.dt:
            return extra, (f"controller: took {took * 1e3:.3g} ms, beyond {CONTROLLER_SHARE:g} of the "
                           f"{self.dt * 1e3:g} ms tick")
        return {s: ctl[s] + extra[s] for s in SIDES}, None

    def _overloaded(self) -> str | None:
        """Why a leg's force this tick (:attr:`~rss_pin.simulator.loop._SideRun.legs`) is beyond its
        effort, or not finite; ``None`` if every leg is within."""
        for r in self.loop.runs.values():
            P = r.side.platform
            if not (np.abs(r.legs) <= P.leg_effort).all():
                k = int(np.argmax(~(np.abs(r.legs) <= P.leg_effort)))
                return (f"leg load: {P.name} leg {k + 1} carries {r.legs[k]:.0f} N, beyond its effort of "
                        f"{P.leg_effort[k]:.0f} N")
        return None

    def _gated(self, q: dict, t: float, log) -> dict:
        for s in SIDES:
            why = self.axes[s].check(q[s], self.dt)
            if why:
                self._hold(f"command gate: {why}", t, log)
                return {s: self.ramps[s].step(self.axes[s]) for s in SIDES}
        return q

    def _fill(self, row, t: float, commands: dict) -> None:
        row[COL["t"]] = t
        if self.loop is not None and not self._sensed:  # (frozen: held, or stopping)
            for j, b in enumerate((self.loop.bc, self.loop.bt)):
                row[1 + 6 * j: 4 + 6 * j] = b.c
                row[4 + 6 * j: 7 + 6 * j] = b.v
        for s in SIDES:
            name = self.axes[s].name
            row[COL[f"{name}_aux"]: COL[f"{name}_aux"] + 7] = commands[s]
            r, d = self.sensors[s], self.drives[s]
            row[LCOL[f"{name}_raw_fx"]: LCOL[f"{name}_raw_fx"] + 6] = r.wrench
            row[LCOL[f"{name}_fb_aux"]: LCOL[f"{name}_fb_aux"] + 7] = self.fb_q[s]
            row[_STREAM_COLS[name]] = (self.age_rdt[s], self.age_fb[s], r.lost, r.stale, r.bad_size, d.bad, d.stale,
                                       d.feedback.flags, self.ferr[s])
            row[LCOL[f"op_{s}_fx"]: LCOL[f"op_{s}_fx"] + 6] = self.op_wrench[s]
        row[LCOL["mode"]] = self.mode
        row[LCOL["reason"]] = float(bool(self.reason))
        for c in ("contact_force", "penetration"):
            if self.mode != RUN:
                row[COL[c]] = math.nan


def _on_the_schedule(rows, dt: float, bridge: float = BRIDGE):
    """The identification's rows ``(time, position, rotation, wrench)`` -- stamped with the drives'
    time, which a late tick or a repeated feedback makes irregular -- on a uniform grid of ``dt``
    (the motion estimates' filter needs one): each reading kept once, then the positions, the
    quaternions (of one sign, normalised) and the wrenches interpolated linearly.
    ``(t, position, quaternion [w, x, y, z], wrench, measured)``: ``measured`` is false at the
    times between readings more than ``bridge`` periods apart (a stall's gap: its wrenches would be
    made up, a line between the readings on either side, while the hardware jolts)."""
    from ..zerog.estimation import _continuous  # (the quaternions of one sign)
    from ..zerog.identification import IdentificationError

    if len(rows) < 2:
        raise IdentificationError(f"{len(rows)} readings of the program's motion: the drives never answered it")
    keep = np.r_[True, np.diff([r[0] for r in rows]) > 0.0]  # a feedback read again is the same reading
    rows = [r for r, k in zip(rows, keep, strict=True) if k]
    t = np.array([r[0] for r in rows])
    pos = np.array([r[1] for r in rows])
    quat = _continuous(np.array([[q.w, q.x, q.y, q.z] for q in (pin.Quaternion(r[2]) for r in rows)]))
    F = np.array([r[3] for r in rows])
    grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)

    def on(x):
        return np.column_stack([np.interp(grid, t, x[:, j]) for j in range(x.shape[1])])

    q = on(quat)
    after = np.searchsorted(t, grid, side="left")  # the first reading at or after each grid time
    nxt = t[np.minimum(after, len(t) - 1)]
    measured = (nxt - t[np.maximum(after - 1, 0)] <= bridge * dt + 1e-9) | (nxt == grid)
    return grid, on(pos), q / np.linalg.norm(q, axis=1, keepdims=True), on(F), measured


def _history_at_rest(runs: dict, t: float, dt: float) -> None:
    """Each side's commanded history (the loop's parts ``runs``): its plate at rest where its
    controller stands, over the nine ticks up to ``t``."""
    for r in runs.values():
        Tp = pin.SE3(r.ctl.Rw, r.ctl.pw)
        for j in range(8, -1, -1):
            r.cmd.push(t - j * dt, Tp, r.ctl.joints)


def deadlines_in_contact(applied, missed, ended) -> str | None:
    """Why a run's docking figures are void, if they are: a deadline missed while the spacecraft
    received the contact (a tick that ends past its period leaves the drives on their last
    segment: the contact in the lab is then not the one the simulation had).

    Args:
        applied: The run's ``applied_contact`` column [N].
        missed: Its ``missed`` column (1: the tick ended past its deadline and a period).
        ended: How long after its deadline each tick ended (``lateness + compute``) [s].

    Returns:
        The reason, or ``None`` when every tick in contact kept its deadline.
    """
    touching = np.abs(np.asarray(applied, float)) > ACTIVE_FORCE
    late = touching & (np.asarray(missed, float) > 0.0)
    if not late.any():
        return None
    worst = float(np.nanmax(np.asarray(ended, float)[late]))
    return (f"the loop missed {int(late.sum())} deadlines in contact (of {int(touching.sum())} ticks, the latest "
            f"ended {worst * 1e3:.2f} ms after its deadline): its figures are void")


def docking_figures(path, docking: Docking) -> dict | None:
    """The docking's figures of a lab run's log, as ``rss-pin dock`` reports them.

    Args:
        path: The run's log (a folder of Parquet parts).
        docking: The run's :class:`~rss_pin.simulator.loop.Docking` (its configuration and layout).

    Returns:
        :func:`~rss_pin.simulator.summary.summarise` over the log's rows in ``run`` mode, with the
        ideal of the configured bodies and law (:meth:`~rss_pin.simulator.loop.Docking.ideal`: the
        emulated lab's truth, not a real lab's), or ``None`` for a run with fewer than three rows
        in ``run`` mode; ``valid`` false, with the reason, when the loop missed a deadline in
        contact (:func:`deadlines_in_contact`).
    """
    from ..hardware.runlog import read_run_log
    from ..simulator.contact import pair_geometry
    from ..simulator.summary import DockLog, summarise

    cols, _, _, _ = read_run_log(path)
    run = cols["mode"] == MODES.index("run")
    if run.sum() < 3:
        return None
    c = docking.config
    log = DockLog(np.column_stack([cols[name][run] for name in COLUMNS]), c)
    out = summarise(log, c["chaser"]["mass"], c["target"]["mass"], c, docking.identification or None,
                    pair_geometry(docking.lab, docking.tip_offset), docking.lab)
    void = deadlines_in_contact(cols["applied_contact"][run], cols["missed"][run],
                                (cols["lateness"] + cols["compute"])[run])
    if void is not None and out["valid"]:
        out.update(valid=False, invalid_reason=void)
    ideal = docking.ideal_of(log) or {}
    out.update(restitution_ideal=ideal.get("restitution"), restitution_normal_ideal=ideal.get("restitution_normal"),
               ideal_after=ideal.get("after"))
    return with_units(out, units.DOCK)


def run_lab(config, log, duration: float | None = None, out=print, view=None, controller=None) -> dict:
    """Run the lab over the network (``rss-pin lab run``).

    Args:
        config: A lab configuration: a mapping or a YAML path (checked here), or one already checked.
        log: The log folder (never overwritten).
        duration: Of the run phase [s] (``None``: the configuration's, else until stopped).
        out: Where lines for the operator go (``print``-like; ``None``: nowhere).
        view: A :class:`~rss_pin.viz.live.LiveView` given each tick's row.
        controller: The user's, called each tick of the run (default: the docking configuration's).

    Returns:
        The run's summary (also in the log), its docking figures under ``docking``.

    Raises:
        ConfigError: A key of the configuration is wrong.
        LabFault: The lab could not be reached, or failed during the set-up.
    """
    from .config import lab_config

    c = config if isinstance(config, dict) and "emulator" in config else lab_config(config)
    return LabRuntime(c, log, duration, out, view, controller).run()
