r"""The emulated lab: both platforms, their sensors and the contact, standing in for the hardware.

It answers the interface the loop drives -- :meth:`EmulatedLab.command` (joint targets in encoder
counts) and :meth:`EmulatedLab.sample` (both sensors and the joint feedback) -- from the same models
as the rest of rss_pin:

* **Axes.** Each platform's seven axes follow the command stream after a transport delay ``delay``:
  the drives interpolate their targets linearly (cyclic synchronous position), so the joints
  reached at time ``t`` are the command stream's at ``t - delay`` (a delay shifts the reached motion
  by exactly itself), optionally through a first-order servo lag ``servo_lag`` per axis (solved
  exactly over each tick for the ramp input).
* **Poses** of the plates come from the joints reached, by forward kinematics of the closed
  chain (:class:`PlateFK`).
* **Contact** between the chaser's probe and the target's face, from those poses
  (:mod:`~rss_pin.simulator.contact`); the rate of penetration is the reached motion's over the
  last tick (exact for the drives' piecewise-linear motion).
* **Sensors** read the hardware's gravity and inertia (the Newton-Euler equations of its true mass
  properties, :class:`~rss_pin.zerog.payload.FastCompensator`, equal to Pinocchio's RNEA,
  at the reached motion: the body twist over the last tick and its change) plus the contact wrench
  at {S}, plus -- with ``noise`` -- a bias, white noise and quantisation; the joint feedback carries
  encoder noise and the counts' quantisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import ConvergenceError
from ..spatial import cross
from ..zerog.payload import FastCompensator
from .contact import ContactLaw
from .lab import SIDES, Lab, Side

# noise of the emulated hardware when ``noise`` is on: a 6-axis sensor of the ATI Omega160 class and
# absolute encoders of a micrometre
FORCE_NOISE, TORQUE_NOISE = 0.3, 0.03  # N, N m (one sigma, white)
FORCE_RESOLUTION, TORQUE_RESOLUTION = 0.0625, 0.005  # N, N m (quantisation step)
BIASES = {"chaser": (4.0, -3.0, 6.0, 0.4, -0.6, 0.2), "target": (-5.0, 2.0, -4.0, -0.3, 0.5, 0.25)}
ENCODER_NOISE = 1e-6  # m or rad (one sigma), beside the counts' own quantisation


@dataclass
class Sample:
    """One reading of the lab at time ``t`` [s].

    ``wrench[side]``: ``F_S`` in {S} (the hardware's wrench on the sensor); ``feedback[side]``: the
    seven axes' encoder counts (aux, legs 1..6). ``truth``: what no real lab gives -- the contact's
    normal force [N] and penetration [m], the reached plate poses ``T_LP`` -- for logs and tests.
    """

    t: float
    wrench: dict
    feedback: dict
    truth: dict = field(default_factory=dict)


class _Axes:
    """One platform's seven axes: the delayed, linearly interpolated command stream (+ servo lag)."""

    def __init__(self, delay: float, servo_lag: float):
        self.delay = delay
        self.lag = servo_lag
        self.times: list[float] = []
        self.targets: list[np.ndarray] = []
        self.y = None  # servo output
        self.t_last = None
        # past the last target: hold it (0), or go on along the last segment for up to this
        # many seconds, then hold -- a drive that misses a setpoint extrapolates (the network lab)
        self.extrapolate = 0.0
        self.accel_limit = None  # (7,) [m/s^2, rad/s^2]: the drive's own acceleration limit, or none
        self.q_lim = self.v_lim = self.t_lim = None

    def push(self, t: float, q: np.ndarray) -> None:
        """Target ``q`` for time ``t`` (before the delay)."""
        self.times.append(t + self.delay)
        self.targets.append(np.asarray(q, float).copy())

    def stream(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The interpolated command at ``t`` and its slope. Sample times never go back, so the
        targets before the segment of ``t`` are dropped."""
        ts = self.times
        if t <= ts[0]:
            return self.targets[0], np.zeros(7)
        if t >= ts[-1]:
            if len(ts) > 2:
                del ts[:-2], self.targets[:-2]
            if self.extrapolate > 0.0 and t > ts[-1] and len(ts) > 1:
                slope = (self.targets[-1] - self.targets[-2]) / (ts[-1] - ts[-2])
                return self.targets[-1] + slope * min(t - ts[-1], self.extrapolate), slope
            return self.targets[-1], np.zeros(7)
        j = len(ts) - 1
        while ts[j - 1] > t:
            j -= 1
        if j > 4:
            del ts[: j - 2], self.targets[: j - 2]
            j = 2
        t0, t1 = ts[j - 1], ts[j]
        slope = (self.targets[j] - self.targets[j - 1]) / (t1 - t0)
        return self.targets[j - 1] + slope * (t - t0), slope

    def reached(self, t: float) -> np.ndarray:
        q = self._servo(t)
        if self.accel_limit is None:
            return q
        # the drive's own profile (the network lab): it follows the stream, never faster in
        # acceleration than ``accel_limit`` -- a late or missing setpoint is a bounded correction
        if self.q_lim is None or t <= self.t_lim:
            self.q_lim, self.v_lim, self.t_lim = q.copy(), np.zeros(7), t
            return self.q_lim
        h = t - self.t_lim
        dv = np.clip((q - self.q_lim) / h - self.v_lim, -self.accel_limit * h, self.accel_limit * h)
        self.v_lim = self.v_lim + dv
        self.q_lim = self.q_lim + self.v_lim * h
        self.t_lim = t
        return self.q_lim

    def _servo(self, t: float) -> np.ndarray:
        u, r = self.stream(t)
        if self.lag <= 0.0:
            return u
        if self.y is None:
            self.y, self.t_last = u.copy(), t
            return self.y
        h = t - self.t_last
        # first-order lag y' = (u - y)/lag under the ramp u(s) = u(t) - r (t - s), exactly
        u0 = u - r * h
        e = math.exp(-h / self.lag)
        self.y = u - r * self.lag + (self.y - u0 + r * self.lag) * e
        self.t_last = t
        return self.y


class PlateFK:
    """Forward kinematics of the plate in {0} from ``[aux, l1..l6]``, warm-started tick to tick (the
    closed chain's Newton, :func:`rss_pin._kernels.plate_from_joints`, 1e-10 m in leg space)."""

    def __init__(self, platform):
        self.platform = platform
        self.geo = _k.pack_geometry(platform, 0.0, 1.0, 1.0)
        self.p, self.R = platform.neutral_position.copy(), platform.neutral_rotation.copy()

    def __call__(self, q) -> pin.SE3:
        status, p, R, pw, Rw = _k.plate_from_joints(np.asarray(q, float), self.p, self.R, self.geo, 1e-10)
        if status:
            raise ConvergenceError("forward kinematics of the joint feedback", 30, float("nan"),
                                   f"{self.platform.name} joints {np.asarray(q).tolist()}")
        self.p, self.R = p, R
        return pin.SE3(Rw, pw)


class _Unit:
    """One side's hardware: axes, forward kinematics, sensor."""

    def __init__(self, side: Side, delay: float, servo_lag: float):
        self.side = side
        self.axes = _Axes(delay, servo_lag)
        self.pose = PlateFK(side.platform)
        self.sensor = FastCompensator(side.hardware, side.platform.sensor_placement)
        self.prev = None  # (t, T_0P, body twist)


class EmulatedLab:
    """Both platforms, sensors and the contact (see the module docstring).

    Args:
        lab: The layout (:func:`~rss_pin.simulator.lab.load_lab`).
        law: The contact's true law.
        delay: Transport delay of every axis [s].
        servo_lag: First-order lag of every axis [s] (0: none).
        noise: Sensor bias, noise and quantisation, and encoder noise.
        tip_offset: Shift of the probe tip in the chaser's {S} [m] (an eccentric contact).
        seed: Of the noise.
    """

    def __init__(self, lab: Lab, law: ContactLaw, delay: float = 0.0, servo_lag: float = 0.0,
                 noise: bool = False, tip_offset=(0.0, 0.0, 0.0), seed: int = 0):
        self.lab = lab
        self.law = law
        self.delay = delay
        self.noise = noise
        self.units = {name: _Unit(lab.side(name), delay, servo_lag) for name in SIDES}
        self.tip_S = lab.chaser.point_S + np.asarray(tip_offset, float)
        self.rng = np.random.default_rng(seed)
        self.bias = {s: np.asarray(BIASES[s]) if noise else np.zeros(6) for s in SIDES}
        self._prev_contact = None  # (t, d, tip in the face's frame)

    # -- the interface the loop drives -----------------------------------------------------------
    def start(self, name: str, times, joints) -> None:
        """The command history before the run: targets ``joints[i]`` (7,) for ``times[i]``."""
        for t, q in zip(times, joints, strict=True):
            self.units[name].axes.push(t, q)

    def command(self, name: str, t: float, counts) -> None:
        """Targets, in encoder counts, for time ``t`` (reached ``delay`` later)."""
        self.units[name].axes.push(t, self.lab.side(name).joints(counts))

    def sample(self, t: float, *, contact: bool = True) -> Sample:
        """Both sensors and the joint feedback at ``t`` (``contact=False``: hardware only)."""
        poses, motion, joints = {}, {}, {}
        for name, u in self.units.items():
            q = u.axes.reached(t)
            joints[name] = q
            T = u.pose(q)
            T_L = u.side.T_L0 * T
            if u.prev is None:
                v, a = np.zeros(6), np.zeros(6)
            else:
                t0, T0, v0 = u.prev
                v = pin.log6(T0.actInv(T)).vector / (t - t0)
                a = (v - v0) / (t - t0)
            u.prev = (t, T, v)
            poses[name], motion[name] = T_L, (T, v, a)
        fn, d, W = self._contact(t, poses) if contact else (0.0, 0.0, {s: np.zeros(6) for s in SIDES})
        wrench, feedback = {}, {}
        for name, u in self.units.items():
            T, v, a = motion[name]
            F = u.sensor.dynamic_wrench(T.rotation, v, a) + W[name] + self.bias[name]
            qf = joints[name]
            if self.noise:
                F = F + self.rng.normal(size=6) * np.repeat([FORCE_NOISE, TORQUE_NOISE], 3)
                res = np.repeat([FORCE_RESOLUTION, TORQUE_RESOLUTION], 3)
                F = np.round(F / res) * res
                qf = qf + self.rng.normal(size=7) * ENCODER_NOISE
            wrench[name] = F
            feedback[name] = u.side.counts(qf)
        return Sample(t, wrench, feedback, {"contact_force": fn, "penetration": d, "poses": poses})

    # -- contact ---------------------------------------------------------------------------------
    def _contact(self, t, poses):
        ch, tg = self.lab.chaser, self.lab.target
        Tc = poses["chaser"] * ch.platform.sensor_placement  # T_LS of each side
        Tt = poses["target"] * tg.platform.sensor_placement
        x = Tc.act(self.tip_S)
        f = Tt.act(tg.point_S)
        n = Tt.rotation @ tg.normal_S
        d = float((f - x) @ n)
        local = Tt.rotation.T @ (x - f)  # the tip in the face's axes
        prev = self._prev_contact
        dd = 0.0 if prev is None else (d - prev[1]) / (t - prev[0])
        slip = np.zeros(3) if prev is None else (local - prev[2]) / (t - prev[0])
        self._prev_contact = (t, d, local)
        zero = {s: np.zeros(6) for s in SIDES}
        inside = np.abs(local - (local @ tg.normal_S) * tg.normal_S).max() <= tg.half_size
        if not inside:
            return 0.0, d, zero
        fn = self.law.normal_force(d, dd)
        if fn <= 0.0:
            return 0.0, d, zero
        F = fn * n
        if self.law.friction > 0.0:
            s_t = Tt.rotation @ (slip - (slip @ tg.normal_S) * tg.normal_S)
            s = float(np.linalg.norm(s_t))
            if s > 0.0:
                F = F - self.law.friction * fn * s_t / max(s, self.law.slip)
        # the wrench on each side's hardware, at its {S}, in its {S} axes (equal and opposite at the tip)
        out = {}
        for name, TS, Fs in (("chaser", Tc, F), ("target", Tt, -F)):
            fS = TS.rotation.T @ Fs
            out[name] = np.concatenate([fS, cross(TS.actInv(x), fS)])
        return fn, d, out
