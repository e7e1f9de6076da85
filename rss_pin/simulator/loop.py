r"""The Robotic Space Simulator loop: two spacecraft, both platforms, the sensors in the loop.

One tick at the loop rate (the paper's Fig. 2, for both platforms at once):

1. **sample** both force/torque sensors and both platforms' joint feedback (encoder counts), and
   take the feedback through forward kinematics to the plates' reached poses;
2. **compensate** each sensor (:class:`~rss_pin.zerog.payload.FastCompensator`: the RNEA of the
   mounted hardware's known or identified mass properties, at the measured orientation), with the
   commanded motion as feed-forward -- the loop knows it, and its delay;
3. **contact**: the delay compensation method (:mod:`~rss_pin.simulator.delay`) decides what of
   the sensed wrenches each spacecraft receives;
4. **advance** both simulated spacecraft, rigid bodies in {L} (free, or Clohessy-Wiltshire with
   ``orbit``), exactly over the tick or sub-stepped under the contact model;
5. **allocate**: each plate's pose that carries its spacecraft, as the twist that reaches it in
   one tick, through each platform's :class:`~rss_pin.allocation.controller.Controller` (strategy
   and QP); if a platform cannot follow (``saturated``), its spacecraft is set to what the
   platform did (an inelastic stop);
6. **command**: aux and leg targets in encoder counts, to the lab.

The lab is the :class:`~rss_pin.simulator.emulator.EmulatedLab` here; the loop only calls its
``start``, ``command`` and ``sample``, which a real lab's runtime answers the same way.

Before the run, :class:`Docking` prepares what a real lab would: it tares the sensors at rest (or
identifies the hardware and the biases from an excitation run, ``payload: identified``) and makes a
slow calibration touch that gives the contact estimator its prior
(:mod:`~rss_pin.simulator.prepare`). The log and its summary are :mod:`~rss_pin.simulator.summary`'s.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..allocation.controller import Controller
from ..errors import ConfigError, ConvergenceError, NonFiniteInputError, OutOfRangeError
from ..platform.kinematics import fastest_scale, leg_lengths
from ..spatial import cross
from ..units import DOCK, with_units
from ..zerog.payload import FastCompensator
from .bodies import Body
from .config import dock_config
from .contact import ContactLaw, PairGeometry, pair_geometry
from .delay import ContactEstimator, make_method
from .emulator import EmulatedLab, PlateFK, contact_arrays, unit_arrays
from .gnc import ControlChain, ControllerError, controller_name, load_controller
from .lab import SIDES, Lab, Side, load_lab
from .orbit import Propagator
from .prepare import Preparation
from .response import Response
from .summary import COL, COLUMNS, DockLog, leg_loads, summarise

_I64, _F64 = np.dtype(np.int64), np.dtype(np.float64)  # (a lab sample's counts and wrenches: RunLoop.sense)
# contact sub-steps: enough that omega_n h stays below this (explicit midpoint, second order)
SUBSTEP_OMEGA_H = 0.02
# the contact model is sub-stepped in a tick whose motion (d + |d'| dt) comes this near where it meets [m]
MEETING_MARGIN = 0.002
# s: an alignment of the axes' commands (Docking.alignment) shorter than this is none
ALIGN_MIN = 1e-4
# m: a lab probe this far clear of the face (and two ticks of its motion) passes the spacecraft no
# sensed wrench under the model compensation: it touches nothing
FREE_GAP = 0.001
# the allocation's rest before the docking (Docking._settled): the aux rate below which it rests
# [m/s or rad/s], over how many ticks running, and at most how long it is given [s]
SETTLE_RATE, SETTLE_TICKS, SETTLE_TIME = 1e-5, 25, 30.0


class _Commanded:
    """Commanded plate poses ``T_0P`` at tick times, and the body motion they imply at a time: the
    history in one flat array (:func:`rss_pin._kernels.cmd_push`, :func:`~rss_pin._kernels.cmd_motion`)
    that :func:`~rss_pin._kernels.sense_side` reads in place; it doubles when full."""

    def __init__(self, capacity: int = 64):
        self.buf = np.zeros(_k.M_T + (1 + _k.M_W) * capacity)

    def push(self, t: float, T: pin.SE3, q) -> None:
        """The pose ``T`` and the joints ``q`` (``[aux, l1..l6]``) commanded for ``t`` (the loop's
        own ticks push theirs in :func:`rss_pin._kernels.side_command`)."""
        if _k.cmd_push(self.buf, float(t), T.rotation, T.translation, np.asarray(q, float)):
            self.grow()

    def grow(self) -> None:
        """Double the history's capacity (it is full)."""
        self.buf = _k.grown(self.buf, _k.M_T, _k.M_W)


class _SideRun:
    """The loop's part for one side: controller, compensator, forward kinematics, history; what it
    reads each tick in flat arrays that :func:`rss_pin._kernels.sense_side` fills in place."""

    def __init__(self, side: Side, body: Body, ctl: Controller, comp: FastCompensator):
        self.side = side
        self.body = body
        self.ctl = ctl
        self.comp = comp
        self.fk = PlateFK(side.platform)
        self.cmd = _Commanded()
        self.T_BP = side.T_PB.inverse()
        self.T_0L = side.T_L0.inverse()
        self.R_BP, self.p_BP = self.T_BP.rotation.copy(), self.T_BP.translation.copy()
        self.R_0L, self.p_0L = self.T_0L.rotation.copy(), self.T_0L.translation.copy()
        self.com_S = side.com_S
        self._geo, self._cst, self.st = unit_arrays(side, comp)
        self._out = np.zeros(18)
        self.twist = np.zeros(6)  # the plate twist commanded this tick (the loop's, written in place)
        self.F_ext = self._out[:6]  # the external wrench in {S}
        self.W = self._out[6:12]  # ... at the spacecraft's centre of mass, {L} axes
        self.legs = self._out[12:18]  # each leg's axial force, positive in compression [N]
        self.align = None  # each axis' command delay that aligns it with the slowest (None: none)
        self._plan_t, self._plan_q = [], []  # the planned joints of the last ticks (the alignment's)
        self._fk_sent = None

    def gate_counts(self, q, lo, hi, tol: float, counts) -> int:
        """The joints ``q`` through the command gate into encoder ``counts`` (written in place)
        (:func:`rss_pin._kernels.gate_counts`, with this side's zero and counts a unit).

        Args:
            q: The joints ``[aux, l1..l6]``.
            lo: Their lower limits.
            hi: Their upper limits.
            tol: How far past a limit a joint may lie.
            counts: ``(7,)`` int64, written.

        Returns:
            The first joint outside its limits, or -1.
        """
        k = self._cst
        return _k.gate_counts(q, lo, hi, tol, k[_k.C_ZERO:_k.C_ZERO + 7], k[_k.C_CPU:_k.C_CPU + 7], counts)

    def aligned(self, t: float, q) -> tuple:
        """The joints to send for ``t`` and their plate pose: each axis the plan's of
        ``t - align[axis]`` (its own servo's lead on the slowest axis's taken out), so that every
        axis reaches the plan as late as the slowest and the plate as planned -- an aux that runs
        against the legs then moves the reached plate by no difference of their responses.

        Args:
            t: The time the joints are for [s].
            q: The planned joints ``[aux, l1..l6]`` for ``t``.

        Returns:
            ``(joints, pose)``: the joints to send and the plate pose they put it at (in {0}).
        """
        self._plan_t.append(float(t))
        self._plan_q.append(np.array(q, float))
        horizon = t - float(self.align.max()) - 2.0 * self.ctl.dt
        while len(self._plan_t) > 2 and self._plan_t[1] <= horizon:
            self._plan_t.pop(0)
            self._plan_q.pop(0)
        T, Q = np.array(self._plan_t), np.array(self._plan_q)
        sent = np.array([np.interp(t - self.align[j], T, Q[:, j]) for j in range(7)])
        if self._fk_sent is None:
            self._fk_sent = PlateFK(self.side.platform)
        return sent, self._fk_sent(sent)

    def arrays(self) -> tuple:
        """What :func:`rss_pin._kernels.sense_side` reads and fills of this side, in its order: the
        plate's state, geometry and constants, the commanded history, the sensor's bias, the
        centre of mass in {S}, the spacecraft's orientation, and :attr:`F_ext`, :attr:`W` and
        :attr:`legs`."""
        return (self.st, self._geo, self._cst, self.cmd.buf, self.comp.bias, self.com_S, self.body.R, self._out)

    def reached(self, counts) -> pin.SE3:
        """``T_0P`` from the joint feedback, by forward kinematics."""
        return self.fk(self.side.joints(counts))

    def plate_target(self) -> pin.SE3:
        """``T_0P`` that carries the spacecraft where it is."""
        return self.T_0L * pin.SE3(self.body.R, self.body.c) * self.T_BP


class Docking(Preparation):
    """A docking run in the emulated lab: configuration (:func:`~rss_pin.simulator.config.dock_config`),
    preparation (tare or identification, calibration touch) and the loop.

    Args:
        config: A mapping or a YAML path over the defaults (``None``: the defaults).
        lab: A layout (default: the config's ``lab``, else the shipped one).
        calibrate: Make the calibration touch (the estimator starts empty without it).
        prepare: Tare (or identify) and calibrate in the emulated lab; ``False`` leaves the biases
            zero and the estimator empty, for a caller that prepares another lab (the network's).
        controller: The user's guidance and control (:mod:`~rss_pin.simulator.gnc`), called each
            tick; default the configuration's ``controller``, else none.
        source: The file the configuration came from, for errors (default: ``config`` when it is
            a path, else ``<config>``).

    Raises:
        ConfigError: A key is wrong, or the platforms cannot follow a spacecraft's velocity at all.

    Attributes:
        prepare_aux: Each side's aux for the set-up (the tare, the probe, the touch), its hexapod at
            neutral: the chaser's leaves ``contact.gap`` to the face.
        run_start: Each side's ``(aux, offset)`` where the run starts: the plate where the set-up
            has it, split between the aux and the hexapod where the allocation rests (``offset``
            of {P} in {C} from neutral, ``None`` at neutral).
    """

    def __init__(self, config=None, *, lab: Lab | None = None, calibrate: bool = True, prepare: bool = True,
                 controller=None, source=None):
        c = self.config = dock_config(config)
        path = self.source = source if source is not None else (
            config if isinstance(config, str | Path) else "<config>")
        period = 1.0 / (c["controller_rate"] or c["rate"])
        self.controller = controller if controller is not None else (
            load_controller(c["controller"], c["controller_args"], path, period) if c["controller"] else None)
        self.controller_name = None if self.controller is None else controller_name(
            self.controller, None if controller is not None else c["controller"])
        self.lab = lab if lab is not None else load_lab(c["lab"])
        self.dt = 1.0 / c["rate"]
        self.lab_delay = c["delay"]  # the emulated lab's truth; the loop's own belief is self.response
        known = c["delay_known"] if c["delay_known"] is not None else c["delay"]
        self.response = Response(known, model="told")  # until measure_response
        self.responses = {s: self.response for s in SIDES}  # each platform's
        self.sensor_delay, self.sensing, self.response_problems = 0.0, {}, []  # (measure_response's)
        self.contact_delay = 0.0  # [s] the contact's delay through the sensors (force_time's)
        self.alignment = {}  # each side's axes' command delays (take_response's; none until measured)
        k = c["contact"]
        self.law = ContactLaw(k["stiffness"], k["damping"], k["law"], k["friction"], exponent=k["exponent"],
                              depth=k["depth"], restitution=k["restitution"])
        self._place()
        self.hardware = {s: self.lab.side(s).hardware for s in SIDES}
        self.bias = {s: np.zeros(6) for s in SIDES}
        self.identification = {}
        self.reset_rate()
        self._units = np.zeros(12)  # the tick's unit contact wrenches on each spacecraft (_advance's scratch)
        self._held_units = np.zeros(15)  # ... and the face's normal, where the model sub-steps
        if prepare and c["payload"] == "identified":
            self.identify()
        elif prepare:
            self.tare()
        if prepare:
            self.measure_response()
        self.estimator = ContactEstimator()
        self.calibration = self.calibrate() if calibrate and prepare else {}
        self.start_run_split()

    # -- where things start ------------------------------------------------------------------------
    def _place(self):
        """The chaser's aux position that leaves ``contact.gap`` along the face normal, and the
        spacecraft's initial body frames {B} in {L}."""
        c, lab = self.config, self.lab
        ch, tg = lab.chaser, lab.target
        oy, oz = c["contact"]["offset"]
        R_LS_c = (ch.T_L0 * self._neutral_plate(ch, 0.0) * ch.platform.sensor_placement).rotation
        self.tip_offset = R_LS_c.T @ np.array([0.0, oy, oz])  # in the chaser's {S}
        if max(abs(oy), abs(oz)) > tg.half_size:
            raise ConfigError(self.source, "contact.offset", [oy, oz], f"misses the face (half size {tg.half_size} m)")

        def penetration(aux):
            Tc = ch.T_L0 * self._neutral_plate(ch, aux) * ch.platform.sensor_placement
            Tt = tg.T_L0 * self._neutral_plate(tg, 0.0) * tg.platform.sensor_placement
            n = Tt.rotation @ tg.normal_S
            return float((Tt.act(tg.point_S) - Tc.act(ch.point_S + self.tip_offset)) @ n)

        d0, d1 = penetration(0.0), penetration(1.0)
        slope = d1 - d0
        A = ch.platform.aux
        if abs(slope) < 1e-9:
            raise ConfigError(lab.source, "chaser.platform", ch.platform.name, "its aux axis does not close the gap")
        aux = (-c["contact"]["gap"] - d0) / slope
        if not A.lower <= aux <= A.upper:
            raise ConfigError(self.source, "contact.gap", c["contact"]["gap"],
                              f"needs the {ch.platform.name} aux at {aux:.4g}, outside [{A.lower:.4g}, {A.upper:.4g}]")
        self.aux0 = {"chaser": aux, "target": 0.0}
        self._contact_k = contact_arrays(lab, ch.point_S + self.tip_offset)  # nominal geometry, no law
        self._m = np.zeros(5)
        # where a caller starts the platforms instead (offsets of {P} in {C} from neutral), and the
        # drives' acceleration and jerk limits the allocation keeps to: none in the emulated run
        self.offset0, self.acceleration, self.jerk = {}, {}, {}
        self.B0 = {}
        for s in SIDES:
            side = lab.side(s)
            self.B0[s] = side.T_L0 * self._neutral_plate(side, self.aux0[s]) * side.T_PB
        # where the run starts: the preparation (the tare, the probe, the touch) keeps the hexapods
        # at neutral, with all their reach; the run starts where its allocation rests
        self.prepare_aux = dict(self.aux0)  # each side's aux for the set-up, its hexapod at neutral
        self._start_B = dict(self.B0)  # (the docking's start, whatever start_from starts a phase from)
        self.run_start = {s: self._settled(s) for s in SIDES}
        for s in SIDES:
            self._check_followable(s)

    def _settled(self, s: str) -> tuple:
        """Where a side's allocation rests with the plate still, ``(aux, offset)``: a strategy that
        shares the motion by the workspace each uses (``workspace``, ``joint-cost``) moves the aux
        against the legs until they balance, up to 0.3 m/s from the hexapod at neutral, and in
        contact any difference between their responses (a servo each its own, a datagram's jitter)
        is a force of the hardware's inertia that the contact receives. The plate and the spacecraft
        start where they would; only the split between the aux and the hexapod differs."""
        side = self.lab.side(s)
        P = side.platform
        ctl = Controller(P, self.config["strategy"], self.dt, aux=self.aux0[s], spacecraft=None,
                         com=side.T_PB.translation)
        still, last, rest = 0, ctl.aux, np.zeros(6)
        for _ in range(int(SETTLE_TIME / self.dt)):
            ctl.tick(rest)
            still = still + 1 if abs(ctl.aux - last) < SETTLE_RATE * self.dt else 0
            last = ctl.aux
            if still >= SETTLE_TICKS:
                break
        return (ctl.aux, None) if ctl.aux == self.aux0[s] else (ctl.aux, P.offset_from_pose(ctl.p, ctl.R))

    def start_from(self, joints: dict) -> None:
        """Start the next phase (the touch, the run) from the platforms' joints: the spacecraft at
        rest where those joints put the plates, the allocations from there.

        Args:
            joints: Each side's ``[aux, l1..l6]`` [m or rad, m].

        Raises:
            ConvergenceError: The forward kinematics of a side's joints does not converge.
        """
        for s in SIDES:
            side = self.lab.side(s)
            P = side.platform
            T = PlateFK(P)(joints[s])
            o, Rc = P.carriage_pose(joints[s][0])
            self.aux0[s] = float(joints[s][0])
            self.offset0[s] = P.offset_from_pose(Rc.T @ (T.translation - o), Rc.T @ T.rotation)
            self.B0[s] = side.T_L0 * T * side.T_PB

    def split_path(self, s: str, dt: float, velocity, acceleration, jerk) -> np.ndarray:
        """A side's joints, tick by tick, from the set-up's split to the run's, the plate held still.

        The aux follows a jerk-limited profile (ruckig) from :attr:`prepare_aux` to :attr:`run_start`'s
        aux, and the legs follow it so that the plate stays where the spacecraft start. A move in
        joint space between the two would not keep the plate still. The aux's limits are cut to what
        the legs allow at the steepest ratio of their rates to the aux's on the way.

        Args:
            s: The side.
            dt: The tick [s].
            velocity: ``(7,)`` the axes' velocity limits to keep [m/s or rad/s].
            acceleration: ``(7,)`` their acceleration limits.
            jerk: ``(7,)`` their jerk limits.

        Returns:
            ``(n, 7)`` the joints after each tick, the last at the run's start, at rest (``(0, 7)``:
            the splits are the same).
        """
        from ruckig import InputParameter, OutputParameter, Result, Ruckig

        side = self.lab.side(s)
        a0, a1 = self.prepare_aux[s], self.run_start[s][0]
        if a0 == a1:
            return np.zeros((0, 7))
        T = self._start_plate(s)
        grid = np.linspace(a0, a1, 41)
        legs = np.array([self._joints_at(side, a, T)[1:] for a in grid])
        slope = max(float(np.abs(np.diff(legs, axis=0) / np.diff(grid)[:, None]).max()), 1e-9)
        v, a, j = (np.asarray(x, float) for x in (velocity, acceleration, jerk))
        r, i, o = Ruckig(1, dt), InputParameter(1), OutputParameter(1)
        i.current_position, i.current_velocity, i.current_acceleration = [a0], [0.0], [0.0]
        i.target_position, i.target_velocity, i.target_acceleration = [a1], [0.0], [0.0]
        i.max_velocity = [min(float(v[0]), float(v[1:].min()) / slope)]
        # (the legs' acceleration has a term of the rate squared too: half of theirs for the aux's share)
        i.max_acceleration = [min(float(a[0]), 0.5 * float(a[1:].min()) / slope)]
        i.max_jerk = [min(float(j[0]), 0.5 * float(j[1:].min()) / slope)]
        out = []
        while True:
            res = r.update(i, o)
            if res not in (Result.Working, Result.Finished):
                raise ConvergenceError("the move between the set-up's and the run's splits", 0, float("nan"),
                                       f"ruckig {res}")
            aux = a1 if res == Result.Finished else o.new_position[0]
            out.append(self._joints_at(side, aux, T))
            if res == Result.Finished:
                return np.array(out)
            o.pass_to_input(i)

    def start_run_split(self) -> None:
        """Put both sides' allocations where the run starts (:attr:`run_start`): the preparation's
        hexapods at neutral, the run's where its allocation rests."""
        for s, (aux, offset) in self.run_start.items():
            self.aux0[s] = aux
            if offset is None:
                self.offset0.pop(s, None)
            else:
                self.offset0[s] = offset

    def start_joints(self, s: str, run: bool = True) -> np.ndarray:
        """A side's joints at the docking's start: the plate where the spacecraft start.

        Args:
            s: The side, ``"chaser"`` or ``"target"``.
            run: Split between the aux and the hexapod where the run's allocation rests
                (:attr:`run_start`); ``False``: as the preparation has them, the hexapod at neutral.

        Returns:
            ``[aux, l1..l6]`` [m or rad, m].
        """
        aux = self.run_start[s][0] if run else self.prepare_aux[s]
        return self._joints_at(self.lab.side(s), aux, self._start_plate(s))

    def _start_plate(self, s: str) -> pin.SE3:
        """``T_0P`` that puts a side's spacecraft where the docking starts."""
        side = self.lab.side(s)
        return side.T_L0.inverse() * self._start_B[s] * side.T_PB.inverse()

    def _check_followable(self, s: str) -> None:
        """Refuse a spacecraft's configured velocity that its platform cannot follow even at the
        start (:func:`~rss_pin.platform.kinematics.fastest_scale`), naming the fastest it allows."""
        side, v = self.lab.side(s), np.asarray(self.config[s]["velocity"], float)
        P = side.platform
        T_LP = self.B0[s] * side.T_PB.inverse()
        R_0L = side.T_L0.rotation.T
        v_P = v[:3] + np.cross(v[3:], T_LP.translation - self.B0[s].translation)  # the plate origin's, in {L}
        aux, offset = self.run_start[s]
        p, R = P.pose_from_offset(np.zeros(6) if offset is None else offset)
        scale = fastest_scale(P, aux, p, R, np.concatenate([R_0L @ v_P, R_0L @ v[3:]]))
        if scale < 1.0:
            unit = "m/s" if np.any(v[:3]) else "rad/s"
            size = float(np.linalg.norm(v[:3] if np.any(v[:3]) else v[3:]))
            aux_unit = "m/s" if P.aux.kind == "prismatic" else "rad/s"
            raise ConfigError(self.source, f"{s}.velocity", self.config[s]["velocity"],
                              f"the {P.name} platform can follow at most {scale * size:.3g} {unit} along it "
                              f"({scale:.3g} of it: its aux at {P.aux.velocity:g} {aux_unit}, its legs at "
                              f"{P.leg_velocity.max():g} m/s)")

    def thrust(self) -> dict | None:
        """The spacecraft's constant thrust, ``chaser.wrench`` and ``target.wrench``.

        Returns:
            ``{side: [f; tau]}`` at each centre of mass, {L} axes [N, N m]; ``None`` when both are zero.
        """
        w = {s: np.asarray(self.config[s]["wrench"], float) for s in SIDES}
        return w if any(x.any() for x in w.values()) else None

    @staticmethod
    def _neutral_plate(side: Side, aux: float) -> pin.SE3:
        P = side.platform
        pw, Rw = P.world_pose(aux, P.neutral_position, P.neutral_rotation)
        return pin.SE3(Rw, pw)

    @property
    def delay(self) -> float:
        """The transport delay the loop takes the lab to have [s]: measured (:meth:`measure_response`),
        or told (``delay_known``; ``delay`` for a loop prepared elsewhere)."""
        return self.response.delay

    @property
    def motion_delay(self) -> float:
        """How long after it is commanded the lab reaches a motion [s]: the responses' effective
        delay, or with the axes aligned (:attr:`alignment`) the slowest axis's of the two platforms.

        Returns:
            The delay [s].
        """
        if not self.alignment:
            return float(self.response.effective_delay)
        return float(max(r.effective_delays.max() for r in self.responses.values()))

    def emulated_lab(self, seed_offset: int = 0) -> EmulatedLab:
        """A new emulated lab of this docking's configuration (its delay, servos, sensors, contact).

        Args:
            seed_offset: Added to the configuration's seed (each phase its own noise).

        Returns:
            The :class:`~rss_pin.simulator.emulator.EmulatedLab`, its axes not yet started.
        """
        return EmulatedLab.from_config(self.config, self.lab, self.tip_offset, self.config["seed"] * 7919 + seed_offset)

    def neutral_joints(self, side: Side, aux: float) -> np.ndarray:
        """``[aux, l1..l6]`` of a side's platform with its hexapod at neutral and its aux at ``aux``.

        Args:
            side: The layout's side.
            aux: The aux position [m or rad].

        Returns:
            The joints [m or rad, m].
        """
        return self._joints_at(side, aux, self._neutral_plate(side, aux))

    def _joints_at(self, side: Side, aux: float, T_0P: pin.SE3) -> np.ndarray:
        """``[aux, l1..l6]`` that put the plate at ``T_0P`` with the aux at ``aux``."""
        P = side.platform
        o, Rc = P.carriage_pose(aux)
        p = Rc.T @ (T_0P.translation - o)
        R = Rc.T @ T_0P.rotation
        return np.concatenate([[aux], leg_lengths(P, p, R)])

    def new_runs(self, bodies: dict, comps: dict, strategy=None) -> dict:
        """Each side's loop parts, at rest where the docking starts (:attr:`aux0`, :attr:`offset0`).

        Args:
            bodies: Each side's :class:`~rss_pin.simulator.bodies.Body` (:meth:`new_bodies`).
            comps: Each side's sensor compensator (:meth:`new_compensators`).
            strategy: The allocation's strategy (default: the configured one).

        Returns:
            ``{side: _SideRun}``: its controller, commanded history and compensator.
        """
        c = self.config
        runs = {}
        for s in SIDES:
            side = self.lab.side(s)
            chosen = c["strategy"] if strategy is None else strategy
            ctl = Controller(side.platform, chosen, self.dt, aux=self.aux0[s], offset=self.offset0.get(s),
                             spacecraft=None, com=side.T_PB.translation, acceleration=self.acceleration.get(s),
                             jerk=self.jerk.get(s))
            runs[s] = _SideRun(side, bodies[s], ctl, comps[s])
            runs[s].cmd.buf[_k.M_SV:_k.M_SV + _k.SERVO_AXES] = self.responses[s].servo.ravel()
            align = self.alignment.get(s)
            if align is not None and float(np.max(align)) > ALIGN_MIN:
                runs[s].align = np.asarray(align, float)
        return runs

    def new_bodies(self, moving: bool) -> dict:
        """The two spacecraft where the docking starts (:attr:`B0`).

        Args:
            moving: With their configured velocities (``False``: at rest).

        Returns:
            ``{side: Body}``.
        """
        c = self.config
        out = {}
        for s in SIDES:
            B = self.B0[s]
            b = Body(c[s]["mass"], np.diag(c[s]["inertia"]), B.translation.copy(), np.zeros(3), B.rotation.copy())
            if moving:
                b.set_twist(c[s]["velocity"])
            out[s] = b
        return out

    def new_compensators(self) -> dict:
        """Each side's compensation of its mounted hardware, with the tare's biases.

        Returns:
            ``{side: FastCompensator}``.
        """
        return {s: FastCompensator(self.hardware[s], self.lab.side(s).platform.sensor_placement,
                                   self.bias[s][:3], self.bias[s][3:]) for s in SIDES}

    # -- contact measurement -------------------------------------------------------------------------
    def _measure(self, runs, smp, t):
        """Each side's reached pose and compensated wrench (:func:`rss_pin._kernels.sense_pair`, at the
        commanded motion ``delay`` ago); the penetration at the reached poses (nominal geometry), its rate
        over the last tick, the sensed normal force (mean of both sensors, compensated) and the
        face normal in {L} -> ``(d, dd, f_m, n_L)``."""
        c, g = runs["chaser"], runs["target"]
        fb, w = smp.feedback, smp.wrench
        failed = _k.sense_pair(np.asarray(fb["chaser"]), np.asarray(w["chaser"], float), np.asarray(fb["target"]),
                               np.asarray(w["target"], float), self.inertia_time(t) - self.delay, self.dt,
                               *c.arrays(), *g.arrays(), self._contact_k, self._m)
        if failed:
            self._fk_failed(runs, fb, failed)
        return self._measured(t, smp.feedback_time, self.force_time(t, smp))

    def inertia_time(self, t: float) -> float:
        """The time whose commanded motion, as the compensation takes it (its twist over the last
        tick and its change since the one before), the readings of the tick ``t`` hold the
        hardware's inertia of: ``t`` less the sensors' delay the probe measured
        (:mod:`~rss_pin.simulator.sensors`; 0 until then).

        Args:
            t: The tick's time [s].

        Returns:
            The time [s].
        """
        return t - self.sensor_delay

    def force_time(self, t: float, smp) -> float:
        """The time a sample's contact force stands for: its reading's time less the contact's
        delay through the sensors (:attr:`contact_delay`).

        The probe measures it (:func:`~rss_pin.simulator.sensors.sensor_timing`): for a sensor that
        samples faster than the loop, its filter's group delay on the motion as it happens; for one
        read once a tick (the emulated lab's without a filter), its inertia's delay. ``lab run``
        keeps the configured ``filter_delay``.

        Args:
            t: The tick's time [s].
            smp: The lab's :class:`~rss_pin.simulator.emulator.Sample` (its ``wrench_time``, when the
                lab stamps its readings).

        Returns:
            The time [s].
        """
        return (t if smp.wrench_time is None else smp.wrench_time) - self.contact_delay

    def _fk_failed(self, runs, feedback, failed: int):
        """The :class:`ConvergenceError` of a side's feedback whose forward kinematics failed
        (``failed``: 1 the chaser's, 2 the target's)."""
        r = runs[SIDES[failed - 1]]
        raise ConvergenceError("forward kinematics of the joint feedback", 30, float("nan"),
                               f"{r.side.platform.name} joints {r.side.joints(feedback[SIDES[failed - 1]]).tolist()}")

    def reset_rate(self) -> None:
        """Forget the last measured penetration: a new phase's (the touch's, the run's) first sample
        has no rate, and the rates are taken from it on."""
        self._d_prev, self._dd_last = None, 0.0

    def _measured(self, t: float, t_read: float | None = None, t_force: float | None = None):
        """:meth:`_measure`'s result from what :func:`rss_pin._kernels.sense_pair` wrote.

        The penetration's rate is taken over the feedback's own times ``t_read`` (default ``t``;
        a feedback no newer than the last keeps the last rate), and the penetration is carried at
        that rate to the time of the sensed force, ``t_force`` (default ``t``): the contact's
        estimate and model pair each force with the penetration of its own time.
        """
        m = self._m
        d = float(m[0])
        t_read = t if t_read is None else t_read
        t_force = t if t_force is None else t_force
        prev = self._d_prev
        if prev is not None and prev[0] >= t_read:  # (the same feedback as the last tick's)
            dd = self._dd_last
        else:
            dd = 0.0 if prev is None else (d - prev[1]) / (t_read - prev[0])
            self._d_prev = (t_read, d)
            self._dd_last = dd
        return d + dd * (t_force - t_read), dd, float(m[1]), m[2:5]

    # -- the run ---------------------------------------------------------------------------------------
    def run(self, duration: float | None = None, progress=None, view=None) -> DockLog:
        """Run the docking in the emulated lab.

        Args:
            duration: How long [s] (default: the configuration's ``duration``).
            progress: Called with 250 every 250 ticks (a progress bar's ``update``).
            view: A :class:`~rss_pin.viz.live.LiveView` given each tick's row when it is complete.

        Returns:
            The log, its summary (:func:`~rss_pin.simulator.summary.summarise`) in ``summary``.

        Raises:
            ControllerError: The user's controller raised (its exception the ``__cause__``),
                returned what no thruster can do, or took longer than its period: the run stops at
                that tick, its log up to there in the error's ``log`` (``summary["stopped"]`` says
                why).
            ConvergenceError: The forward kinematics of the joint feedback failed.
            OutOfRangeError: A command left the axes' limits (a defect upstream: never sent).
        """
        dt = self.dt
        duration = self.config["duration"] if duration is None else duration
        n = int(round(duration / dt))
        lab = self.emulated_lab(0)
        loop = RunLoop(self, self.new_bodies(True))
        self._prefill(lab, loop.runs, loop.prop)
        data = np.zeros((n + 1, len(COLUMNS)))
        ticks = np.zeros(n)
        thrust = self.thrust()
        stopped = failure = None
        t = 0.0
        clock = time.perf_counter
        for k in range(n + 1):
            t_start = clock()
            smp = lab.sample(t)
            row = data[k]
            W = loop.sense(smp, t, row)
            if k == n:
                break
            if self.controller is not None:
                try:
                    extra = self._control(t, loop, W, thrust, row, k)
                except ControllerError as exc:  # the run ends here, its log kept, then the error raised
                    failure, stopped = exc, str(exc)
                    data, ticks = data[:k + 1], ticks[:k]
                    break
            else:
                extra = thrust
            loop.advance(W, row, extra)
            t += dt
            loop.allocate(t, row)
            for s, counts in loop.counts.items():
                lab.command(s, t, counts)
            ticks[k] = clock() - t_start
            if view is not None:
                view.push(row)
            if progress is not None and k % 250 == 0:
                progress(250)
        # the commanded joints and flags of the last row are those of the tick before
        cmd = slice(COL["slide_aux"], COL["saturated"] + 1)
        last = len(data) - 1
        if last > 0 and stopped is None:
            data[last, cmd] = data[last - 1, cmd]
        log = DockLog(data, self.config, calibration=self.calibration, tick_times=ticks)
        log.summary = summarise(log, loop.bc.mass, loop.bt.mass, self.config, self.identification, loop.geo,
                                self.lab)
        if stopped is not None:
            log.summary["stopped"] = stopped
        if failure is not None:
            failure.log = log
            raise failure
        return log

    def _control(self, t: float, loop: RunLoop, W: dict, thrust: dict | None, row, tick: int | None = None) -> dict:
        """The user's controller's wrenches for tick ``tick`` at ``t`` (:class:`~rss_pin.simulator.gnc.ControlChain`:
        navigation, the controller at its rate, the bounds, the thrusters), logged as the spacecraft
        receive them, and added to the thrust; raises :class:`~rss_pin.simulator.gnc.ControllerError`."""
        out = loop.chain(t, loop.bodies, W, loop.geo, tick)
        extra = {}
        for s in SIDES:
            w = out[s]
            row[COL[f"{s}_cmd_fx"]:COL[f"{s}_cmd_fx"] + 6] = w
            extra[s] = w if thrust is None else w + thrust[s]
        return extra

    def _advance(self, bc: Body, bt: Body, W: dict, f_m: float, d_r: float, dd_r: float, method, geo, prop, mu,
                 row, tangential=None) -> None:
        """Step both spacecraft over the tick under what the method makes of the sensed wrenches
        ``W`` (at each centre of mass, {L}); log what they received. ``tangential``: the sensed
        forces' tangential parts, which the contact model's friction replaces (``None``: none)."""
        dt, est = self.dt, self.estimator
        Wc, Wt = W["chaser"], W["target"]
        if method.substeps and tangential is not None:
            # the lab's friction, delayed, is taken out as the normal force is: the model's friction acts on
            # the simulated slip instead (and none where the simulated bodies are apart)
            Tc, Tt = tangential
            r_c = bc.R @ geo.tip
            r_t = bc.c + r_c - bt.c
            Wc = Wc - np.concatenate([Tc, cross(r_c, Tc)])
            Wt = Wt - np.concatenate([Tt, cross(r_t, Tt)])
        if method.substeps:
            # what the model explains at the reached poses is taken out, and run on the simulated ones;
            # where the model cannot act within the tick, both bodies are stepped under the rest in
            # the same call that finds so (the bodies' arrays written in place)
            f_model_r = est.force(d_r, dd_r)
            if est.ready and abs(d_r - est.meeting) < abs(dd_r) * dt:
                # within a tick's travel of where the surfaces meet, whether a sample falls before or
                # after it is its timing's chance, and a law that starts at c d' (Kelvin-Voigt's) jumps
                # there: the normal force's residual is that chance, not a force to pass on
                f_model_r = f_m
            Phi, Gam = prop.matrices(dt)
            stepped, fx_c, fx_t = _k.pair_advance_held(
                geo.tip, geo.face, geo.normal, float(geo.half_size), bc.c, bc.v, bc.R, bc.L, bc.inertia_inv, bc.mass,
                bt.c, bt.v, bt.R, bt.L, bt.inertia_inv, bt.mass, Wc, Wt, f_model_r, est.ready, est.meeting,
                MEETING_MARGIN, Phi, Gam, prop.origin, dt, self._held_units)
            if stepped:
                applied = 0.0
            else:  # the model acts: sub-stepped on the simulated poses
                U = self._held_units  # U*: a unit contact force's wrench on each, and the face's normal
                n_L = U[12:15]
                held_c, held_t = Wc - f_model_r * U[:6], Wt - f_model_r * U[6:12]
                # (the simulated bodies lead the lab's by the response's delay: on a stiffening law
                # their penetration's slope is the steeper)
                k_t = est.tangent_stiffness(float(d_r) + abs(dd_r) * (self.motion_delay + 2.0 * dt))
                nsub = max(2, int(math.ceil(math.sqrt(k_t / mu) * dt / SUBSTEP_OMEGA_H)))
                Fc = _substep_model(bc, bt, held_c, held_t, geo, est.model(), prop, dt, nsub)
                applied = float(Fc[:3] @ n_L)
                fx_c, fx_t = held_c[0] + Fc[0], held_t[0] - Fc[0]
        else:  # the contact's state, the method's force, both bodies stepped in place: two compiled calls
            U = self._units
            d, dd, inside = _k.pair_units(geo.tip, geo.face, geo.normal, float(geo.half_size), bc.c, bc.R, bc.v, bc.L,
                                          bc.inertia_inv, bt.c, bt.R, bt.v, bt.L, bt.inertia_inv, U)
            applied = method.normal_force(f_m, dd) if inside else f_m
            Phi, Gam = prop.matrices(dt)
            fx_c, fx_t, d_after = _k.pair_step_held_into(
                bc.c, bc.v, bc.R, bc.L, bc.inertia_inv, bc.mass, bt.c, bt.v, bt.R, bt.L, bt.inertia_inv, bt.mass,
                Wc, Wt, f_m - applied, U, Phi, Gam, prop.origin, dt, geo.tip, geo.face, geo.normal,
                float(geo.half_size), inside)
            if inside:
                method.observe(applied, d_after - d)
        row[COL["chaser_fx"]], row[COL["target_fx"]], row[COL["applied_contact"]] = fx_c, fx_t, applied

    def _allocate(self, r: _SideRun, t: float) -> bool:
        """The platform's tick that carries its spacecraft to where it is at ``t`` (its joints then
        in ``r.ctl``); whether it saturated. A platform that cannot follow sets its spacecraft to
        what it did (an inelastic stop)."""
        ctl, dt = r.ctl, self.dt
        _k.plate_twist_into(r.body.R, r.body.c, r.R_0L, r.p_0L, r.R_BP, r.p_BP, ctl.pw, ctl.Rw, dt, r.twist)
        saturated, s, applied = ctl.tick(r.twist)
        if saturated:
            twist = s * applied
            T_LP = r.side.T_L0 * pin.SE3(ctl.Rw, ctl.pw)
            B = T_LP * r.side.T_PB
            r.body.c, r.body.R = B.translation.copy(), B.rotation.copy()
            w_L = r.side.T_L0.rotation @ twist[3:]
            v_L = r.side.T_L0.rotation @ twist[:3] + cross(w_L, B.translation - T_LP.translation)
            r.body.set_twist(np.concatenate([v_L, w_L]))
        return saturated

class RunLoop:
    """One run's tick, in three calls, for any lab that answers ``sample``/``command`` (the
    emulated one in :meth:`Docking.run`, the network in :mod:`rss_pin.hardware`):

    * :meth:`sense` -- screen the sample, reach the plates' poses, compensate, update the contact
      estimator, log the state; returns the sensed wrenches at the centres of mass;
    * :meth:`advance` -- both spacecraft over the tick (plus any ``extra`` wrenches, e.g. the
      operator's);
    * :meth:`allocate` -- each platform's joints for the next tick, through the command gate.

    Args:
        docking: The prepared :class:`Docking` (configuration, layout, biases, estimator).
        bodies: The two spacecraft (:meth:`Docking._bodies`).
    """

    def __init__(self, docking: Docking, bodies: dict):
        d = self.docking = docking
        c = d.config
        self.bodies = bodies
        self.bc, self.bt = bodies["chaser"], bodies["target"]
        self.prop = Propagator.of(c["orbit"], self.bt.c.copy())
        self.runs = d.new_runs(bodies, d.new_compensators())
        self.mu = self.bc.mass * self.bt.mass / (self.bc.mass + self.bt.mass)
        self.method = make_method(c["compensation"], d.estimator, d.dt, d.motion_delay, self.mu)
        self.learn = c["compensation"] in ("model", "damping")
        self.gated = c["compensation"] == "model"  # (sense's: nothing passed on while clearly apart)
        d.reset_rate()
        self.geo = pair_geometry(d.lab, d.tip_offset)
        # the user's controller chain of this run (navigation, rate, thrusters: their own state)
        self.chain = None if d.controller is None else ControlChain(d.controller, d.controller_name, c, d.dt)
        self.gate = _LabGate(d.lab)
        self._screen = (*self.gate.counts["chaser"], *self.gate.counts["target"])  # sense_log_pair's
        self._W = {s: r.W for s, r in self.runs.items()}  # what sense returns (written in place)
        self._Wx = {s: np.zeros(6) for s in SIDES}  # ... plus advance's extra wrenches
        self.counts = {s: np.zeros(7, np.int64) for s in SIDES}  # each side's last command in encoder counts
        self._cols = {s: COL[f"{r.side.platform.name}_aux"] for s, r in self.runs.items()}  # its joints' in a row
        self._legs = {s: COL[f"{r.side.platform.name}_f1"] for s, r in self.runs.items()}  # ... and its legs' forces
        self._meas = None
        self._tangential = None  # the sensed forces' tangential parts, once the estimator has found friction

    def sense(self, smp, t: float, row) -> dict:
        """Measure a tick's sample and log the state.

        Args:
            smp: The lab's :class:`~rss_pin.simulator.emulator.Sample` (wrenches and encoder counts).
            t: The tick's time [s].
            row: The log's row for this tick, filled in place.

        Returns:
            Each side's sensed wrench at its spacecraft's centre of mass, {L} axes, in the loop's own
            arrays, which the next ``sense`` writes.

        Raises:
            NonFiniteInputError: The lab's first sample is not fit to use (nothing to hold in its place).
            ConvergenceError: The forward kinematics of the joint feedback failed.
        """
        d, est = self.docking, self.docking.estimator
        bc, bt = self.bc, self.bt
        fb, w = smp.feedback, smp.wrench
        fc, wc, ft, wt = fb["chaser"], w["chaser"], fb["target"], w["target"]
        code = -1
        # (dtypes compared by value: an array a compiled call made has a dtype of its own, equal, not the same)
        if (type(fc) is type(ft) is type(wc) is type(wt) is np.ndarray and fc.dtype == _I64 and ft.dtype == _I64
                and wc.dtype == _F64 and wt.dtype == _F64 and fc.shape == ft.shape == (7,)
                and wc.shape == wt.shape == (6,)):
            # the lab's arrays, of the compiled call's types: screened, sensed and logged in that call
            code = _k.sense_log_pair(fc, wc, ft, wt, *self._screen, d.inertia_time(t) - d.delay, d.dt,
                                     *self.runs["chaser"].arrays(),
                                     *self.runs["target"].arrays(), d._contact_k, d._m, row, bc.c, bc.v, bc.R, bc.L,
                                     bc.inertia_inv, bc.mass, bt.c, bt.v, bt.R, bt.L, bt.inertia_inv, bt.mass,
                                     COL["energy"])
        if code >= 0:
            row[COL["dropped"]] = self.gate.keep(smp)
            if code > 0:
                d._fk_failed(self.runs, fb, code)
            d_r, dd_r, f_m, n_L = d._measured(t, smp.feedback_time, d.force_time(t, smp))
        else:  # a sample to screen (what it drops replaced by the last), or of other types: call by call
            row[COL["dropped"]] = self.gate.screen(smp)
            d_r, dd_r, f_m, n_L = d._measure(self.runs, smp, t)
            _k.log_pair(row, bc.c, bc.v, bc.R, bc.L, bc.inertia_inv, bc.mass, bt.c, bt.v, bt.R, bt.L,
                        bt.inertia_inv, bt.mass, COL["energy"])
        _k.log_attitudes(row, COL["chaser_qw"], bc.R, bc.L, bc.inertia_inv, bt.R, bt.L, bt.inertia_inv)
        for s, r in self.runs.items():
            at = self._legs[s]
            row[at:at + 6] = r.legs
        self._tangential = None
        if self.learn:
            est.update(d_r, dd_r, f_m)  # (the estimator gates its samples by the geometry too)
        # the lab's probe clearly clear of the face, by its own reached geometry: what the sensors
        # read is the compensation's residual (the drives' jitter, an axis's servo beside the
        # others'), no force of the contact -- no friction to learn from, and under the model
        # compensation nothing the spacecraft receive
        apart = d_r - (est.meeting if est.ready else 0.0) < -(FREE_GAP + abs(dd_r) * 2.0 * d.dt)
        if self.learn and f_m > est.threshold and not apart:
            self._tangential = self._friction(f_m, n_L)
        if self.gated and apart:
            for x in self._W.values():
                x[:] = 0.0
        elif self.gated:
            # a contact between the two pushes them equally and oppositely: the force both sensors
            # read in common (each side's hardware's inertia beyond the compensation, a filter of
            # its own) is none of it, and passed on it would change the pair's momentum -- it is
            # taken out at each sensor, where it acts (its moment about the centre of mass with it)
            Wc, Wt = self._W["chaser"], self._W["target"]
            common = 0.5 * (Wc[:3] + Wt[:3])
            for r, x in ((self.runs["chaser"], Wc), (self.runs["target"], Wt)):
                x[:3] -= common
                x[3:] += cross(r.body.R @ r.com_S, common)
        row[COL["t"]] = t
        truth = smp.truth
        row[COL["contact_force"]] = truth.get("contact_force", math.nan)
        row[COL["penetration"]] = truth.get("penetration", math.nan)
        row[COL["est_stiffness"]], row[COL["est_damping"]] = est.stiffness, est.damping
        self._meas = (f_m, d_r, dd_r)
        return self._W

    def advance(self, W: dict, row, extra: dict | None = None) -> None:
        """Step both spacecraft over the tick under the sensed wrenches.

        Args:
            W: Each side's sensed wrench at its centre of mass (:meth:`sense`'s).
            row: The tick's log row, filled in place.
            extra: Each side's further wrench ``[f; tau]`` at the centre of mass in {L} (thrust, the
                controller's, an operator's), or ``None``.
        """
        if extra is not None:  # (summed into the loop's arrays: W and extra stay as they are)
            for s in SIDES:
                np.add(W[s], extra[s], out=self._Wx[s])
                row[COL[f"{s}_thrust_fx"]] = extra[s][0]
            W = self._Wx
        else:
            row[COL["chaser_thrust_fx"]] = row[COL["target_thrust_fx"]] = 0.0
        f_m, d_r, dd_r = self._meas
        self.docking._advance(self.bc, self.bt, W, f_m, d_r, dd_r, self.method, self.geo, self.prop, self.mu, row,
                              self._tangential)

    def _friction(self, f_m: float, n_L) -> tuple | None:
        """The tangential part of each sensed force (the lab's friction), about the reached face's
        normal ``n_L``, given to the estimator; the two forces once it has found friction, else ``None``."""
        est = self.docking.estimator
        n = np.array(n_L, float)
        Fc, Ft = self._W["chaser"][:3], self._W["target"][:3]
        Tc, Tt = Fc - (Fc @ n) * n, Ft - (Ft @ n) * n
        est.update_friction(f_m, 0.5 * (math.sqrt(Tc @ Tc) + math.sqrt(Tt @ Tt)))
        return (Tc, Tt) if est.friction > 0.0 else None

    def allocate(self, t: float, row) -> dict:
        """Each side's joints for the next tick, checked by the command gate.

        Args:
            t: The time the joints are for [s].
            row: The tick's log row, filled in place (the commands, whether a platform saturated).

        Returns:
            Each side's ``[aux, l1..l6]`` [m or rad, m]; their encoder counts are in :attr:`counts`.

        Raises:
            OutOfRangeError: A command is not within its axis's limits (never sent).
        """
        out = {}
        sat = False
        gate = self.gate
        for s, r in self.runs.items():
            sat |= self.docking._allocate(r, t)
            lo, hi = gate.limits[s]
            if r.align is None:
                # the commanded pose into the history, the joints through the gate, in counts and the log
                k, full = _k.side_command(r.ctl._X, r.cmd.buf, t, lo, hi, gate.TOLERANCE, r._cst, self.counts[s],
                                          row, self._cols[s])
                if full:
                    r.cmd.grow()
                out[s] = r.ctl.joints
            else:  # each axis aligned with the slowest (_SideRun.aligned): what is sent is what is pushed
                q, T = r.aligned(t, r.ctl.joints)
                r.cmd.push(t, T, q)
                k = r.gate_counts(q, lo, hi, gate.TOLERANCE, self.counts[s])
                at = self._cols[s]
                row[at:at + 7] = q
                out[s] = q
            if k >= 0:
                gate.refuse(s, out[s], k)
        row[COL["saturated"]] = float(sat)
        return out


class _LabGate:
    """The loop's guard on what passes between it and the lab, from each side's axis limits
    (derived once).

    :meth:`screen`: a sample whose wrench or encoder counts are not finite, or whose counts lie
    outside the axes' range (by more than 1 % of it), is dropped -- the side's previous reading is
    held and the tick flagged -- so that it never reaches a compensator, an estimator or a command.
    With no previous reading (the first), it raises. Its limits are the last gate
    before the lab (:func:`rss_pin._kernels.side_command`, :meth:`refuse`): a command that is not
    finite or not within the axes' limits is a defect upstream, never sent.
    """

    TOLERANCE = 1e-9  # of a command past its limit [m, rad]

    def __init__(self, lab: Lab):
        self.limits, self.counts = {}, {}
        for s in SIDES:
            side = lab.side(s)
            P = side.platform
            lo, hi = P.joint_limits
            self.limits[s] = (lo, hi)
            pad = 0.01 * (hi - lo)
            self.counts[s] = tuple(np.sort(np.array([side.counts(lo - pad), side.counts(hi + pad)]), axis=0))
        self.last = None

    def screen(self, smp) -> float:
        """Drop (and replace) what is bad in ``smp``; 1.0 if anything was, else 0.0."""
        bad = []
        for s in SIDES:
            w, fb = np.asarray(smp.wrench[s], float), np.asarray(smp.feedback[s])
            lo, hi = self.counts[s]
            if not (w.shape == (6,) and fb.shape == (7,) and fb.dtype.kind in "iuf" and _k.sample_ok(w, fb, lo, hi)):
                bad.append(s)
        if bad and self.last is None:
            raise NonFiniteInputError(f"the lab's first sample ({', '.join(bad)}: wrench {smp.wrench[bad[0]]}, "
                                      f"counts {smp.feedback[bad[0]]}): nothing to hold in its place", 0, math.nan)
        for s in bad:
            smp.wrench[s], smp.feedback[s] = self.last.wrench[s], self.last.feedback[s]
        self.last = smp
        return float(bool(bad))

    def keep(self, smp) -> float:
        """A sample found fit to use (:func:`rss_pin._kernels.sense_log_pair` screened it): kept as
        the last, to stand in for what a later one drops; 0.0 (nothing dropped)."""
        self.last = smp
        return 0.0

    def refuse(self, s: str, joints, k: int) -> None:
        """:class:`~rss_pin.errors.OutOfRangeError` for side ``s``'s command ``joints`` ``[aux,
        l1..l6]``, whose entry ``k`` is not within its limits (NaN is not; the loop's check is
        :func:`rss_pin._kernels.gate_counts`)."""
        lo, hi = self.limits[s]
        raise OutOfRangeError(f"{s} command [aux, l1..l6][{k}]", float(joints[k]), float(lo[k]), float(hi[k]))


def _substep_model(a: Body, b: Body, held_a, held_b, geo: PairGeometry, model, prop: Propagator, h: float,
                   n: int) -> np.ndarray:
    """:func:`~rss_pin.simulator.bodies.advance_pair` under the estimated contact model, compiled
    (``model``: :meth:`~rss_pin.simulator.estimator.ContactEstimator.model`, the law and friction)."""
    hs = h / n
    Phi_h, Gam_h = prop.matrices(hs)
    Phi_2, Gam_2 = prop.matrices(0.5 * hs)
    (a.c, a.v, a.R, a.L, b.c, b.v, b.R, b.L, W) = _k.substep_pair(
        a.c, a.v, a.R, a.L, a.inertia_inv, a.mass, b.c, b.v, b.R, b.L, b.inertia_inv, b.mass, held_a, held_b,
        geo.tip, geo.face, geo.normal, geo.half_size, np.asarray(model, float), Phi_h, Gam_h, Phi_2, Gam_2,
        prop.origin, hs, n)
    return W


def dock(config=None, path=None, progress=None, view=None, source=None) -> DockLog:
    """Prepare and run a docking, and set the ideal beside it in the summary.

    Args:
        config: A mapping or a YAML path over the defaults (``None``: the defaults).
        path: Where to save the log (CSV, or Parquet by suffix); ``None``: not saved.
        progress: Called with 250 every 250 ticks.
        view: A :class:`~rss_pin.viz.live.LiveView` given each tick's row.
        source: The configuration's file, for errors.

    Returns:
        The log; its summary holds the run's figures, ``restitution_ideal``,
        ``restitution_normal_ideal``, ``ideal_after``, the calibration and the measured response.

    Raises:
        ConfigError: A key of the configuration is wrong (the file, the key and the value named).
        ControllerError: The user's controller failed (:meth:`Docking.run`); the log up to its
            tick is saved at ``path`` first.
        OutputFileError: ``path`` cannot be written.
    """
    d = Docking(config, source=source)
    try:
        log = d.run(progress=progress, view=view)
    except ControllerError as exc:  # (the log up to the failing tick kept where it was asked for)
        if path is not None and exc.log is not None:
            exc.log.save(path)
        raise
    ideal = d.ideal_of(log)
    log.summary["restitution_ideal"] = None if ideal is None else ideal["restitution"]
    log.summary["restitution_normal_ideal"] = None if ideal is None else ideal["restitution_normal"]
    log.summary["ideal_after"] = None if ideal is None else ideal["after"]
    log.summary["calibration"] = d.calibration
    log.summary["delay_measured"] = d.response.delay
    log.summary["response"] = d.response.as_dict()
    with_units(log.summary, DOCK)
    if path is not None:
        log.save(path)
    return log


# (COLUMNS, DockLog, leg_loads and summarise live in summary.py; imported from here as before)
__all__ = ["COLUMNS", "DockLog", "Docking", "RunLoop", "dock", "leg_loads", "summarise"]
