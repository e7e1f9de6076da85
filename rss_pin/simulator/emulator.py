r"""The emulated lab: both platforms, their sensors and the contact, standing in for the hardware.

It answers the interface the loop drives -- :meth:`EmulatedLab.command` (joint targets in encoder
counts) and :meth:`EmulatedLab.sample` (both sensors and the joint feedback) -- from the same models
as the rest of rss_pin:

* **Axes.** Each platform's seven axes follow the command stream after a transport delay ``delay``:
  the drives interpolate their targets linearly (cyclic synchronous position), so the joints
  reached at time ``t`` are the command stream's at ``t - delay`` (a delay shifts the reached motion
  by exactly itself), optionally through a servo per axis: a first-order lag ``servo_lag`` in series
  with a second-order response of ``servo_bandwidth`` [Hz] and ``servo_damping_ratio`` (solved
  exactly over each tick for the ramp input, from the steady state of the motion before the first
  sample).
* **Poses** of the plates come from the joints reached, by forward kinematics of the closed
  chain (the Newton of :class:`PlateFK`, in :func:`rss_pin._kernels.emulate_unit`).
* **Contact** between the chaser's probe and the target's face, from those poses
  (:mod:`~rss_pin.simulator.contact`); the rate of penetration is the reached motion's over the
  last tick (exact for the drives' piecewise-linear motion).
* **Sensors** read the hardware's gravity and inertia (the Newton-Euler equations of its true mass
  properties, :class:`~rss_pin.zerog.payload.FastCompensator`, equal to Pinocchio's RNEA,
  at the reached motion: the body twist over the last sample interval and its change between the
  intervals' middles, right for samples at irregular times too) plus the contact wrench
  at {S}, plus -- with ``noise`` -- a bias, white noise and quantisation; the joint feedback carries
  encoder noise and the counts' quantisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import ConvergenceError, OutOfRangeError
from ..platform.loads import plate_inertia
from ..zerog.payload import FastCompensator
from .contact import ContactLaw
from .filters import SensorFilter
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
    ``feedback_time`` and ``wrench_time``: when the drives read that feedback and the sensors that
    wrench, on the loop's clock [s] (``None``: at ``t``). A network lab's drives answer a tick's
    command with the positions of their last sample, so the next tick reads feedback about a
    period old; its sensors stream, so their newest reading is at most a sensor period old.
    """

    t: float
    wrench: dict
    feedback: dict
    truth: dict = field(default_factory=dict)
    feedback_time: float | None = None
    wrench_time: float | None = None


def servo_array(lag: float = 0.0, bandwidth: float | None = None, damping_ratio: float = 0.7) -> np.ndarray:
    """One axis' servo as the compiled calls take it (:data:`rss_pin._kernels.SERVO_LAG` and after).

    Args:
        lag: The first-order lag [s].
        bandwidth: The second-order response's bandwidth [Hz] (``None``: none).
        damping_ratio: Its damping ratio.

    Returns:
        ``[lag [s], natural frequency [rad/s] (0: none), damping ratio]``.
    """
    return np.array([float(lag), 0.0 if bandwidth is None else 2.0 * math.pi * float(bandwidth), float(damping_ratio)])


def _per_axis(value, what: str) -> list:
    if np.ndim(value) == 0 or value is None:
        return [value] * 7
    if len(value) != 7:
        raise ValueError(f"{what}: {len(value)} values, one for the aux and each of the six legs (7) expected")
    return list(value)


def servo_axes(lag=0.0, bandwidth=None, damping_ratio=0.7) -> np.ndarray:
    """A platform's seven servos, the aux's then each leg's, as the compiled calls take them.

    Args:
        lag: The first-order lag [s]: one for every axis, or seven.
        bandwidth: The second-order response's bandwidth [Hz] (``None``: none): one, or seven.
        damping_ratio: Its damping ratio: one, or seven.

    Returns:
        ``(7, 3)``: a row of :func:`servo_array` an axis.

    Raises:
        ValueError: A list that is not of seven values.
    """
    rows = zip(_per_axis(lag, "lag"), _per_axis(bandwidth, "bandwidth"), _per_axis(damping_ratio, "damping_ratio"),
               strict=True)
    return np.array([servo_array(float(a), b, float(z)) for a, b, z in rows])


class _Axes:
    """One platform's seven axes: the delayed, linearly interpolated command stream (+ each axis'
    servo), in one flat array that the compiled calls read and update in place
    (:func:`rss_pin._kernels.axes_reached`; it doubles when full). ``servo``: :func:`servo_axes`'s
    ``(7, 3)``, one :func:`servo_array` for every axis, or a first-order lag alone [s]."""

    def __init__(self, delay: float, servo, capacity: int = 32):
        self.delay = delay
        if np.ndim(servo) == 0:
            servo = servo_array(float(servo))
        servo = np.asarray(servo, float)
        self.servo = np.ascontiguousarray(np.tile(servo, (7, 1)) if servo.shape == (3,) else servo).ravel()
        self.buf = np.zeros(_k.A_T + 8 * capacity)
        # past the last target: hold it (0), or go on along the last segment for up to this
        # many seconds, then hold -- a drive that misses a setpoint extrapolates (the network lab)
        self.extrapolate = 0.0
        self.accel_limit = None  # (7,) [m/s^2, rad/s^2]: the drive's own acceleration limit, or none
        self._no_accel = np.zeros(7)

    def push(self, t: float, q) -> None:
        """Target ``q`` for time ``t`` (before the delay)."""
        if _k.axes_push(self.buf, t + self.delay, np.asarray(q, float)):
            self._grow()

    def push_counts(self, t: float, counts, cst) -> None:
        """:meth:`push` of targets in encoder counts (``cst``: the side's constants, their zero
        offsets and counts per unit)."""
        if _k.axes_push_counts(self.buf, t + self.delay, np.asarray(counts), cst):
            self._grow()

    def _grow(self) -> None:
        self.buf = _k.grown(self.buf, _k.A_T, 7)

    def stream(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The interpolated command at ``t`` and its slope (:func:`rss_pin._kernels.axes_stream`)."""
        u, r = np.empty(7), np.empty(7)
        _k.axes_stream(self.buf, t, self.extrapolate, u, r)
        return u, r

    def _limits(self):
        a = self.accel_limit
        return (self._no_accel, False) if a is None else (np.asarray(a, float), True)

    def reached(self, t: float) -> np.ndarray:
        """Where the axes stand at ``t`` (:func:`rss_pin._kernels.axes_reached`)."""
        out = np.empty(7)
        _k.axes_reached(self.buf, t, self.servo, self.extrapolate, *self._limits(), out)
        return out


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


def _pack(size: int, parts) -> np.ndarray:
    out = np.zeros(size)
    for at, x in parts:
        x = np.ravel(np.asarray(x, float))
        out[at:at + x.size] = x
    return out


def unit_arrays(side: Side, comp: FastCompensator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One side's arrays for :func:`rss_pin._kernels.emulate_unit` and :func:`~rss_pin._kernels.sense_unit`.

    Args:
        side: The layout's side.
        comp: Its sensor's compensator.

    Returns:
        ``(geometry, constants, state)``: the platform's packed geometry; its {0} in {L}, the
        compensator's parameters, the axes' encoder zero offsets and counts per unit, and the
        plate's inertia; and a fresh state (the forward kinematics' guess at neutral, no sample yet).
    """
    P = side.platform
    cst = _pack(_k.C_SIZE, ((_k.C_RL0, side.T_L0.rotation), (_k.C_PL0, side.T_L0.translation), (_k.C_RPS, comp.R_PS),
                            (_k.C_XSP, comp.X_SP), (_k.C_PI, comp.pi), (_k.C_G, comp.g),
                            (_k.C_ZERO, side.zero_offset), (_k.C_CPU, side.counts_per_unit),
                            (_k.C_PLATE, plate_inertia(P).toDynamicParameters())))
    st = _pack(_k.U_SIZE, ((_k.U_P, P.neutral_position), (_k.U_R, P.neutral_rotation)))
    st[_k.U_T] = math.nan
    return _k.pack_geometry(P, 0.0, 1.0, 1.0), cst, st


def contact_arrays(lab: Lab, tip_S, law: ContactLaw | None = None) -> np.ndarray:
    """The contact's constants for :func:`rss_pin._kernels.emulate_contact` and :func:`~rss_pin._kernels.measure_pair`.

    Args:
        lab: The layout.
        tip_S: The probe's tip in the chaser's {S} [m].
        law: The contact law (``None``: the geometry only).

    Returns:
        The sensors' placements, the tip, the face and the law's parameters, packed.
    """
    ch, tg = lab.chaser, lab.target
    Sc, St = ch.platform.sensor_placement, tg.platform.sensor_placement
    k = _pack(_k.K_SIZE, ((_k.K_RC, Sc.rotation), (_k.K_PC, Sc.translation), (_k.K_RT, St.rotation),
                          (_k.K_PT, St.translation), (_k.K_TIP, tip_S), (_k.K_FACE, tg.point_S), (_k.K_N, tg.normal_S)))
    k[_k.K_HALF] = tg.half_size
    if law is not None:
        k[_k.K_LAW:_k.K_LAW + _k.LAW_SIZE] = law.array
        k[_k.K_MU], k[_k.K_SLIP] = law.friction, law.slip
    return k


class _Unit:
    """One side's hardware: axes, and the plate's and sensor's state in one flat array that
    :func:`rss_pin._kernels.emulate_unit` updates in place (forward kinematics warm-started from it,
    the last sample's pose and twist, the pose in {L}, the hardware's dynamic wrench)."""

    def __init__(self, side: Side, delay: float, servo):
        self.side = side
        self.axes = _Axes(delay, servo)
        self.geo, self.cst, self.st = unit_arrays(side, FastCompensator(side.hardware, side.platform.sensor_placement))
        self.dynamic = self.st[_k.U_F:_k.U_F + 6]  # the hardware's wrench on the sensor, {S}
        self.R_LP = self.st[_k.U_RL:_k.U_RL + 9].reshape(3, 3)
        self.p_LP = self.st[_k.U_PL:_k.U_PL + 3]


def side_servos(lag=0.0, bandwidth=None, damping_ratio=0.7) -> dict:
    """Each side's seven servos from a configuration's values.

    Args:
        lag: The first-order lag [s]: one for every axis, seven (the aux, then each leg), or a
            mapping of either by side.
        bandwidth: The second-order response's bandwidth [Hz] (``None``: none), as ``lag``.
        damping_ratio: Its damping ratio, as ``lag``.

    Returns:
        ``{side: (7, 3)}`` (:func:`servo_axes`).
    """
    def of(value, s):
        return value[s] if isinstance(value, dict) else value

    return {s: servo_axes(of(lag, s), of(bandwidth, s), of(damping_ratio, s)) for s in SIDES}


class EmulatedLab:
    """Both platforms, sensors and the contact (see the module docstring).

    Args:
        lab: The layout (:func:`~rss_pin.simulator.lab.load_lab`).
        law: The contact's true law.
        delay: Transport delay of every axis [s].
        servo_lag: First-order lag [s] (0: none): of every axis, of each ``[aux, l1..l6]``, or a
            mapping of either by side (:func:`side_servos`).
        noise: Sensor bias, noise and quantisation, and encoder noise.
        tip_offset: Shift of the probe tip in the chaser's {S} [m] (an eccentric contact).
        seed: Of the noise and the jitter.
        servo_bandwidth: Natural frequency of the second-order response in series with the lag [Hz]
            (``None``: none), as ``servo_lag``.
        servo_damping_ratio: That response's damping ratio, as ``servo_lag``.
        jitter: Each command datagram's transport delay varies by up to this either way,
            uniformly [s]; the loop is not told (less than half a loop period).
        sensor_filter: The sensors' filter (:func:`~rss_pin.simulator.filters.filter_spec`), or
            ``None``: the reading is the wrench at its time.
        sensor_rate: The rate at which filtered sensors sample [Hz]: faster than the loop, each
            sample's contact of the time its inertia stands for (the change of the twists over the
            intervals either side of the last sample: a sample back).
    """

    def __init__(self, lab: Lab, law: ContactLaw, delay: float = 0.0, servo_lag=0.0,
                 noise: bool = False, tip_offset=(0.0, 0.0, 0.0), seed: int = 0, servo_bandwidth=None,
                 servo_damping_ratio=0.7, *, jitter: float = 0.0, sensor_filter: dict | None = None,
                 sensor_rate: float = 4000.0):
        self.lab = lab
        self.law = law
        self.delay = delay
        self.noise = noise
        self.servo = side_servos(servo_lag, servo_bandwidth, servo_damping_ratio)
        self.units = {name: _Unit(lab.side(name), delay, self.servo[name]) for name in SIDES}
        self.tip_S = lab.chaser.point_S + np.asarray(tip_offset, float)
        self.rng = np.random.default_rng(seed)
        self.bias = {s: np.asarray(BIASES[s]) if noise else np.zeros(6) for s in SIDES}
        self._k = contact_arrays(lab, self.tip_S, law)
        self._touching = False
        self._sensed_contact = np.zeros(12)  # the contact's wrench on each sensor at the last physics sample
        self.onsets = []  # (t, the closing speed [m/s]) of each time the probe met the face: the truth
        self._prev_contact = np.zeros(_k.CONTACT_STATE)  # [has, t, d, the tip in the face's axes, onset speed]
        self._t_last = -math.inf
        self._t_phys = -math.inf  # the last time the physics was sampled at (a sensor's tick, or a reading)
        self._contact_out = np.zeros(14)  # [f_n, d, W_chaser, W_target]
        self._noise_sd = np.repeat([FORCE_NOISE, TORQUE_NOISE], 3)
        self._resolution = np.repeat([FORCE_RESOLUTION, TORQUE_RESOLUTION], 3)
        self._no_noise = np.zeros(_k.NOISE_SIZE)
        self.jitter = float(jitter)
        self._jitter_rng = np.random.default_rng([seed, 1])  # (its own: the noise's draws stay as without jitter)
        self.sensor_filter = sensor_filter
        self.fast_sensors = sensor_filter is not None  # (sampled faster than the loop: the filtered ones)
        self.sensor_period = 1.0 / sensor_rate
        self.filters = None if sensor_filter is None else {s: SensorFilter(sensor_filter, 6, sensor_rate)
                                                           for s in SIDES}

    @classmethod
    def from_config(cls, config: dict, lab: Lab, tip_offset=(0.0, 0.0, 0.0), seed: int = 0) -> EmulatedLab:
        """The emulated lab a docking configuration describes (its lab's truths).

        Args:
            config: A checked docking configuration (:func:`~rss_pin.simulator.config.dock_config`).
            lab: The layout.
            tip_offset: Shift of the probe tip in the chaser's {S} [m].
            seed: Of the noise and the jitter.

        Returns:
            The lab: ``delay``, ``jitter``, the servos, ``noise``, ``sensor_filter`` and the contact.
        """
        k = config["contact"]
        law = ContactLaw(k["stiffness"], k["damping"], k["law"], k["friction"], exponent=k["exponent"],
                         depth=k["depth"], restitution=k["restitution"])
        return cls(lab, law, config["delay"], config["servo_lag"], config["noise"], tip_offset, seed=seed,
                   servo_bandwidth=config["servo_bandwidth"], servo_damping_ratio=config["servo_damping_ratio"],
                   jitter=config["jitter"], sensor_filter=config["sensor_filter"], sensor_rate=config["sensor_rate"])

    # -- the interface the loop drives -----------------------------------------------------------
    def start(self, name: str, times, joints) -> None:
        """The command history before the run.

        Args:
            name: The side, ``"chaser"`` or ``"target"``.
            times: The targets' times [s].
            joints: The targets ``[aux, l1..l6]``, one a time.
        """
        for t, q in zip(times, joints, strict=True):
            self.units[name].axes.push(t, q)

    def draw_jitter(self) -> float:
        """One draw of the lab's jitter: a datagram's transport time less its mean [s].

        Returns:
            Uniform in ``[-jitter, jitter]`` (0 without jitter).
        """
        return float(self._jitter_rng.uniform(-self.jitter, self.jitter)) if self.jitter else 0.0

    def command(self, name: str, t: float, counts) -> None:
        """A target for a time, reached after the lab's delay (and its jitter) and servo.

        Args:
            name: The side.
            t: The time it is for [s].
            counts: The target in encoder counts (7,).
        """
        u = self.units[name]
        u.axes.push_counts(t + self.draw_jitter(), counts, u.cst)

    def sample(self, t: float, *, contact: bool = True) -> Sample:
        """Both sensors and the joint feedback at a time after the last sample's.

        The motion's rates are taken over the interval since the physics was last sampled (the last
        reading, or with a filter the sensors' last tick). With a filter the sensors sample at their
        rate and the reading is the filter's output.

        Args:
            t: The time [s].
            contact: Include the contact (``False``: the hardware only).

        Returns:
            The sample: wrenches, encoder counts, and the truth (the contact force, the penetration
            and the plates' poses at the sensors' reading).

        Raises:
            OutOfRangeError: ``t`` is not after the last sample's time.
        """
        if not t > self._t_last:  # (its rates would be over no time)
            raise OutOfRangeError("the emulated lab's sample time t [s] (after the last sample's)", t, self._t_last,
                                  None, open_lower=True)
        self._t_last = t
        if self.filters is None:
            self._t_phys = t
            out = self._physics(t, contact, self.noise)
            return Sample(t, {"chaser": out[2], "target": out[3]}, {"chaser": out[0], "target": out[1]}, out[4])
        t_w = t_f = t
        times = {t}
        if self.filters is not None:  # the sensors' own ticks since the last, but for one within a ns of a reading
            T = self.sensor_period
            k = math.floor(self._t_phys / T) + 1 if math.isfinite(self._t_phys) else math.ceil(max(t_w, t_f) / T)
            while k * T < max(t_w, t_f) - 1e-9:
                if k * T > self._t_phys + 1e-9 and min(abs(k * T - t_w), abs(k * T - t_f)) > 1e-9:
                    times.add(k * T)
                k += 1
        counts = wrench = truth = None
        for tk in sorted(times):
            self._t_phys = tk
            fc, ft, wc, wt, tr = self._physics(tk, contact, self.noise and self.filters is None)
            if self.filters is not None:
                wc, wt = self._contact_back(wc, wt)
                raw = {"chaser": wc, "target": wt}
                for s in SIDES:
                    if self.noise:
                        raw[s] = raw[s] + self.rng.normal(size=6) * self._noise_sd
                    raw[s] = self.filters[s].update(tk, raw[s])
                wc, wt = raw["chaser"], raw["target"]
            if tk == t_f:
                counts = {"chaser": fc, "target": ft}
            if tk == t_w:
                wrench, truth = {"chaser": wc.copy(), "target": wt.copy()}, tr
        if self.noise and self.filters is not None:  # the sensors' output is quantised after their filter
            for s in SIDES:
                wrench[s] = np.rint(wrench[s] / self._resolution) * self._resolution
        return Sample(t, wrench, counts, truth)

    def _contact_back(self, wc, wt) -> tuple:
        """The last physics sample's wrenches with the contact of the one before: a sensor's sample
        of the hardware's inertia (the change of the mean twists over the intervals either side of
        the last sample's time) stands a sample back, and its contact is of that time too, so that
        the sensor delays both alike."""
        now = self._contact_out[2:14].copy()
        wc, wt = wc - now[:6] + self._sensed_contact[:6], wt - now[6:] + self._sensed_contact[6:]
        self._sensed_contact = now
        return wc, wt

    def _physics(self, t: float, contact: bool, noisy: bool) -> tuple:
        """The lab at ``t``: both sides' counts and wrenches (``noisy``: with the sensors' noise and
        quantisation; the encoders' noise whenever ``noise`` is on), and the truth."""
        if self.noise:  # per side: the wrench's 6 standard normals, the encoders' 7 noises (_k.NOISE_*)
            noise = self.rng.normal(size=_k.NOISE_SIZE)
            for side in range(2):
                at = side * _k.NOISE_SIDE + _k.NOISE_ENCODER
                noise[at:at + 7] *= ENCODER_NOISE
        else:
            noise = self._no_noise
        ch, tg = self.units["chaser"], self.units["target"]
        a, b = ch.axes, tg.axes
        fc, ft = np.empty(7, np.int64), np.empty(7, np.int64)
        wc, wt = np.empty(6), np.empty(6)
        failed = _k.emulate_pair(t, a.buf, a.servo, a.extrapolate, *a._limits(), ch.st, ch.geo, ch.cst, b.buf, b.servo,
                                 b.extrapolate, *b._limits(), tg.st, tg.geo, tg.cst, self._k, self._prev_contact,
                                 contact, self._contact_out, noise, noisy, self._noise_sd, self._resolution,
                                 self.bias["chaser"], self.bias["target"], fc, ft, wc, wt)
        if failed:
            u = ch if failed == 1 else tg
            raise ConvergenceError("forward kinematics of the reached joints", 30, float("nan"),
                                   f"{u.side.platform.name} joints {u.axes.reached(t).tolist()}")
        fn, d = float(self._contact_out[0]), float(self._contact_out[1])
        if contact and d > 0.0 and not self._touching:  # an onset: the truth the tests hold the touch to
            self.onsets.append((t, float(self._prev_contact[6])))
        self._touching = contact and d > 0.0
        poses = {"chaser": pin.SE3(ch.R_LP, ch.p_LP), "target": pin.SE3(tg.R_LP, tg.p_LP)}
        return fc, ft, wc, wt, {"contact_force": fn, "penetration": d, "poses": poses}
