r"""The lab's response, measured: the drives' transport delay and servo dynamics.

A real lab answers its setpoints after a transport delay and through each drive's servo, neither of
which the loop is told. Before a run the loop measures them from its own commands and the joint
feedback: a short probe motion (:func:`probe_motion`, a multisine of every axis, small enough to
touch nothing) is commanded, and :func:`fit_response` finds the model that best replays the
feedback from the commands,

.. math:: q(t) = S\left(u(t - \tau)\right),

with ``u`` the drives' piecewise-linear command stream, ``tau`` the transport delay (one for a
platform: a datagram carries every axis' setpoint) and ``S`` each axis' own servo: a first-order lag
``T_1`` in series with a second-order response of natural frequency :math:`\omega_n = 2\pi f_n` and
damping ratio :math:`\zeta`, a third order in all. Four candidates are fitted for each axis (delay
alone; with the lag; with the second order; with both) by least squares, and the one of least
Bayesian information criterion is kept, so that jitter and noise are not fitted as dynamics.

The loop uses the result twice: the sensors' compensation takes the hardware's motion as each
axis' commanded motion through its measured servo (its inertia needs the acceleration the hardware
really has, and an aux slower than the legs moves the plate while the allocation holds it still),
and the delay compensation takes the measured delay. A fit that explains too little of an axis'
motion, or finds a servo faster than the loop can see, is no model of the lab:
:meth:`Response.problems` says which axis and which figure.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .. import _kernels as _k
from ..errors import OutOfRangeError
from .emulator import servo_array, servo_axes

# the probe: a multisine of these frequencies [Hz] (capped below a tenth of the loop rate), each
# component's amplitude the smaller of a position and an acceleration bound, so that the hardware's
# inertia stays small and the motion stays far within every stroke
PROBE_FREQUENCIES = (0.7, 1.3, 2.9, 4.7, 7.1, 11.3, 17.9, 27.1)
PROBE_POSITION = 4e-4  # m (rad on a turntable) per component
PROBE_ACCELERATION = 0.4  # m/s^2 per component
# s: long enough that a lag and a second order stand out of the drives' jitter (their signatures are
# a fraction of a percent of the motion)
PROBE_DURATION = 3.0
# a fit whose residual's RMS is below this share of the motion's spread replays the feedback to
# the encoders' rounding (1e-8 m in a probe of a few 1e-5 m spread): its further starts are skipped
EXACT_FIT = 2e-4
MAX_SAMPLES = 1000  # the fit's, at most (a probe at 250 Hz has about 875)
# the fit's bounds: delay and lag [s], natural frequency [Hz], damping ratio
BOUNDS = {"delay": (0.0, 0.5), "lag": (0.0, 0.1), "bandwidth": (2.0, 500.0), "damping_ratio": (0.15, 3.0)}
# a fit whose residual is above this share of the axis' commanded motion (its RMS) explains too little
# of it to stand for the lab: the axis is not a linear servo after a delay (or its feedback is not its own)
RESIDUAL_LIMIT = 0.05
AXES = ("aux", "l1", "l2", "l3", "l4", "l5", "l6")
DELAY_AXES = 3  # the axes whose own fits give the platform's delay (their median)
LAG_RESOLUTION = 1e-5  # s: a lag shorter than this cannot be told from the delay's rounding


def _values(x) -> list:
    return list(x) if isinstance(x, list | tuple | np.ndarray) else [x] * 7


@dataclass(frozen=True)
class Response:
    """A lab's response to its commands: a transport delay, then each axis' servo.

    Each servo field is one value for every axis, or seven (the aux's, then each leg's).

    Attributes:
        delay: Transport delay [s].
        lag: First-order lag [s] (0: none).
        bandwidth: Natural frequency of the second-order response [Hz] (``None``: none).
        damping_ratio: Its damping ratio.
        rms: The fit's residual, RMS over every axis and sample [m or rad] (NaN when not fitted).
        model: Which candidate was kept: ``delay``, ``lag``, ``second-order`` or ``lag+second-order``
            (``told``: not measured, the delay as configured).
        share: Each axis' residual as a share of its commanded motion's RMS (``None``: not fitted).
    """

    delay: float
    lag: float | tuple = 0.0
    bandwidth: float | None | tuple = None
    damping_ratio: float | tuple = 0.7
    rms: float = math.nan
    model: str | tuple = "delay"
    share: tuple | None = None

    @property
    def servo(self) -> np.ndarray:
        """Each axis' servo as the compiled calls take it (:func:`~rss_pin.simulator.emulator.servo_axes`)."""
        return servo_axes(self.lag, self.bandwidth, self.damping_ratio)

    @property
    def effective_delays(self) -> np.ndarray:
        r"""Each axis' delay at low frequency [s]: :math:`\tau + T_1 + 2\zeta/\omega_n`."""
        out = []
        for lag, bw, z in zip(_values(self.lag), _values(self.bandwidth), _values(self.damping_ratio), strict=True):
            out.append(self.delay + lag + (0.0 if bw is None else 2.0 * z / (2.0 * math.pi * bw)))
        return np.array(out)

    @property
    def effective_delay(self) -> float:
        """The median of the axes' :attr:`effective_delays` [s]."""
        return float(np.median(self.effective_delays))

    def problems(self, rate: float) -> list[str]:
        """What makes this fit no model of the lab, axis by axis: a residual above
        :data:`RESIDUAL_LIMIT` of the motion, a second order faster than the loop can see (above half
        its rate), a delay or lag at the fit's bound.

        Args:
            rate: The loop rate [Hz].

        Returns:
            One sentence a problem, naming the axis and the figure (empty: none).
        """
        out = []
        lo_d, hi_d = BOUNDS["delay"]
        if self.model != "told" and not self.delay < hi_d:
            out.append(f"the delay {self.delay:.4g} s is at the fit's bound {hi_d:g} s")
        for k, (lag, bw) in enumerate(zip(_values(self.lag), _values(self.bandwidth), strict=True)):
            if self.share is not None and not self.share[k] <= RESIDUAL_LIMIT:
                out.append(f"{AXES[k]}: the fit's residual is {self.share[k]:.1%} of the commanded motion, beyond "
                           f"{RESIDUAL_LIMIT:.0%}: not a servo after a delay, or its feedback is not its own")
            if bw is not None and bw > 0.5 * rate:
                out.append(f"{AXES[k]}: a second order of {bw:.4g} Hz, faster than the {rate:g} Hz loop can see "
                           f"(above {0.5 * rate:g} Hz)")
            if lag >= BOUNDS["lag"][1]:
                out.append(f"{AXES[k]}: the lag {lag:.4g} s is at the fit's bound {BOUNDS['lag'][1]:g} s")
        return out

    def describe(self) -> str:
        """The response in a line: the delay and each axis' model (the legs' once, when they agree).

        Returns:
            For instance ``"delay 4.00 ms; aux lag 5.0 ms; legs second-order 24.6 Hz"``.
        """
        def one(k):
            lag, bw = _values(self.lag)[k], _values(self.bandwidth)[k]
            parts = ([f"lag {lag * 1e3:.1f} ms"] if lag > 0.0 else []) + ([f"{bw:.1f} Hz"] if bw else [])
            return " + ".join(parts) or "no servo"

        axes = [one(k) for k in range(7)]
        out = f"delay {self.delay * 1e3:.2f} ms"
        if len(set(axes)) == 1:
            return f"{out}; every axis {axes[0]}"
        legs = "; ".join(f"{AXES[k]} {axes[k]}" for k in range(1, 7)) if len(set(axes[1:])) > 1 else f"legs {axes[1]}"
        return f"{out}; aux {axes[0]}; {legs}"

    def as_dict(self) -> dict:
        """The response as plain numbers, for a run's summary.

        Returns:
            ``{"delay", "lag", "bandwidth", "damping_ratio", "rms", "model"}`` [s, s, Hz]: one value
            for every axis, or a list of seven (aux first); the second order's ``None`` without one.
        """
        def plain(x, f=float):
            if isinstance(x, list | tuple | np.ndarray):
                return [None if v is None else f(v) for v in x]
            return None if x is None else f(x)

        zeta = self.damping_ratio
        if isinstance(self.bandwidth, tuple):
            zeta = [None if b is None else float(z) for b, z in zip(self.bandwidth, _values(zeta), strict=True)]
        elif self.bandwidth is None:
            zeta = None
        return {"delay": float(self.delay), "lag": plain(self.lag), "bandwidth": plain(self.bandwidth),
                "damping_ratio": plain(zeta), "rms": float(self.rms), "model": plain(self.model, str)}


def probe_motion(rate: float, duration: float = PROBE_DURATION, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The probe's offset from rest at the loop's ticks: a multisine, faded in and out.

    Args:
        rate: The loop rate [Hz]; components at or above a tenth of it are left out.
        duration: The probe's length [s].
        seed: Of the components' phases.

    Returns:
        ``(t, s)``: tick times from 0 [s] and the offset at each [m or rad].

    Raises:
        OutOfRangeError: ``duration`` shorter than 0.5 s or ``rate`` below 10 Hz.
    """
    if not duration >= 0.5:
        raise OutOfRangeError("probe duration [s]", duration, 0.5, None)
    if not rate >= 10.0:
        raise OutOfRangeError("loop rate [Hz]", rate, 10.0, None)
    t = np.arange(int(round(duration * rate)) + 1) / rate
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, len(PROBE_FREQUENCIES))
    s = np.zeros_like(t)
    for f, phi in zip(PROBE_FREQUENCIES, phases, strict=True):
        if f < rate / 10.0:
            w = 2.0 * math.pi * f
            s += min(PROBE_POSITION, PROBE_ACCELERATION / (w * w)) * np.sin(w * t + phi)
    fade = np.clip(np.minimum(t, t[-1] - t) / 0.2, 0.0, 1.0)  # a smooth start and end: no jolt at either
    return t, s * (0.5 - 0.5 * np.cos(math.pi * fade))


def replay(response: Response, cmd_times, commands, sample_times) -> np.ndarray:
    """The joints a lab of ``response`` reaches at ``sample_times`` under ``commands``.

    Args:
        response: The lab's response.
        cmd_times: ``(n,)`` the times the targets are for [s], increasing.
        commands: ``(n, 7)`` the targets ``[aux, l1..l6]`` (or ``(n, k)``, ``k < 7``: the first k axes').
        sample_times: ``(m,)`` increasing times [s]; the servo starts in its steady state at the first.

    Returns:
        ``(m, k)`` the joints reached (:func:`rss_pin._kernels.servo_replay`, axis by axis).
    """
    commands = np.asarray(commands, float)
    T, S = np.ascontiguousarray(cmd_times, float), np.ascontiguousarray(sample_times, float)
    servo = response.servo
    out = np.empty((len(S), commands.shape[1]))
    col = np.empty(len(S))
    for j in range(commands.shape[1]):
        _k.servo_replay(T, np.ascontiguousarray(commands[:, j]), S, float(response.delay), servo[j], col)
        out[:, j] = col
    return out


_CANDIDATES = {  # the parameters each model fits, in order
    "delay": ("delay",),
    "lag": ("delay", "lag"),
    "second-order": ("delay", "bandwidth", "damping_ratio"),
    "lag+second-order": ("delay", "lag", "bandwidth", "damping_ratio"),
}


def _response(model: str, x) -> Response:
    p = dict(zip(_CANDIDATES[model], x, strict=True))
    return Response(delay=p["delay"], lag=p.get("lag", 0.0), bandwidth=p.get("bandwidth"),
                    damping_ratio=p.get("damping_ratio", 0.7), model=model)


def _xcorr_delay(cmd_times, commands, sample_times, feedback) -> float:
    """The delay of the feedback's velocity behind the commands', from their cross-correlation."""
    u = np.array([np.interp(sample_times, cmd_times, commands[:, j]) for j in range(commands.shape[1])]).T
    du, dq = np.diff(u, axis=0), np.diff(feedback, axis=0)
    h = float(np.median(np.diff(sample_times)))
    best, lag_best = -np.inf, 0
    for k in range(min(int(BOUNDS["delay"][1] / h) + 2, len(du) // 2)):
        c = float(np.sum(du[:len(du) - k] * dq[k:]))
        if c > best:
            best, lag_best = c, k
    return lag_best * h


def _fit_axis(cmd_times, u, sample_times, y, fitted, delay, start, tol: float = 1e-10,
              max_bandwidth: float = math.inf) -> tuple:
    """One axis' model (:data:`_CANDIDATES`) with the fewest parameters for its residual, by the
    Bayesian information criterion (``n ln(RSS / n) + p ln n``): a part of the servo is kept only
    where it explains more than its parameters' share of what jitter and noise leave. ``delay``
    fixes the delay (``None``: fitted from ``start``); ``tol`` is the fits' relative tolerance of
    their cost. Returns ``(rss, model, x, residual)``."""
    from scipy.optimize import least_squares  # (its import costs a lab loop, which needs none of it, 0.5 s)

    span = float(np.std(u)) or 1.0
    n = int(fitted.sum())
    T, U, S = np.ascontiguousarray(cmd_times), np.ascontiguousarray(u), np.ascontiguousarray(sample_times)
    out = np.empty(len(S))
    target = y[fitted] / span
    exact = n * EXACT_FIT ** 2  # a cost this low is a replay to the counts' rounding

    def residual(x, model):
        p = dict(zip(_CANDIDATES[model], x if delay is None else [delay, *x], strict=True))
        _k.servo_replay(T, U, S, float(p["delay"]), servo_array(p.get("lag", 0.0), p.get("bandwidth"),
                                                                p.get("damping_ratio", 0.7)), out)
        return out[fitted] / span - target

    def fit(model, starts):
        names = _CANDIDATES[model]
        free = names if delay is None else names[1:]
        if not free:
            res = residual([], model)
            return float(res @ res), np.array([delay]), res
        bounds = ([BOUNDS[m][0] for m in free], [BOUNDS[m][1] for m in free])
        best = None
        for x0 in starts:
            x0 = np.clip(x0 if delay is None else x0[1:], bounds[0], bounds[1])
            sol = least_squares(residual, x0, bounds=bounds, args=(model,), x_scale="jac", xtol=100 * tol,
                                ftol=tol, diff_step=1e-3, max_nfev=80)
            cost = float(sol.fun @ sol.fun)
            if best is None or cost < best[0]:
                best = (cost, sol.x, sol.fun)
            if best[0] <= exact:  # (replayed to the encoders' rounding: no other start can do better)
                break
        x = best[1] if delay is None else np.concatenate([[delay], best[1]])
        return best[0], x, best[2]

    d0 = start if delay is None else delay
    fits = {"delay": fit("delay", [[d0]])}
    d1 = float(fits["delay"][1][0])
    fits["lag"] = fit("lag", [[0.5 * d1, 0.5 * d1], [d1, 1e-3]])
    fits["second-order"] = fit("second-order", [[0.5 * d1, 1.4 / (2 * math.pi * max(0.5 * d1, 1e-3)), 0.7],
                                                [d1, 60.0, 0.7], [d1, 20.0, 0.5]])
    x_lag, x_two = fits["lag"][1], fits["second-order"][1]
    fits["lag+second-order"] = fit("lag+second-order", [[x_lag[0], x_lag[1], 60.0, 0.7],
                                                        [x_two[0], 1e-3, x_two[1], x_two[2]],
                                                        [0.5 * d1, 0.5 * x_lag[1] + 1e-4, 25.0, 0.6]])

    def bic(model):
        rss = max(fits[model][0], 1e-300)
        return n * math.log(rss / n) + len(_CANDIDATES[model]) * math.log(n)

    # a lag shorter than LAG_RESOLUTION is the delay's rounding, not a servo: the model without it
    for rich in ("lag", "lag+second-order"):
        if fits[rich][1][1] < LAG_RESOLUTION:
            fits.pop(rich)
    # ... and a mode faster than the loop can see (above half its rate) is the ticks' timing (a busy
    # machine's late ticks), not a servo: the models without one (which the residual's check holds)
    for rich, at in (("second-order", 1), ("lag+second-order", 2)):
        if rich in fits and fits[rich][1][at] > max_bandwidth:
            fits.pop(rich)
    keep = min(fits, key=bic)
    rss, x, res = fits[keep]
    return rss * span * span, keep, x, res * span


def fit_response(cmd_times, commands, sample_times, feedback, *, delay_known: float | None = None,
                 skip: float = 0.0, max_samples: int = MAX_SAMPLES) -> Response:
    """The lab's response that best replays its ``feedback`` from its ``commands``: a transport
    delay, then each axis' own servo.

    Three axes (:data:`DELAY_AXES`: the first, a middle and the last that move) are fitted alone
    first, delay included; the delay of the platform is the median of theirs (one datagram carries
    every axis' setpoint), and each axis is fitted again with it fixed. For each, the model (a
    delay alone, a lag, a second order, or both in series) is the one of least Bayesian information
    criterion, so that jitter and noise are not fitted as dynamics.

    Args:
        cmd_times: ``(n,)`` the times the targets are for [s], increasing.
        commands: ``(n, 7)`` or ``(n, k)`` targets (the aux and the legs, or any axes).
        sample_times: ``(m,)`` the feedback's times [s], increasing; the servo starts at rest at
            the first.
        feedback: ``(m, 7)`` the joints the lab reported.
        delay_known: The delay, when it is known [s]: only the servos are fitted.
        skip: Samples before ``sample_times[0] + skip`` are replayed but not fitted [s].
        max_samples: At most this many samples are fitted, evenly strided (the replay is exact
            between any two, so a fast loop's probe costs no more than a slow one's).

    Returns:
        The :class:`Response` fitted: its servo fields one value if every axis agrees, else seven.

    Raises:
        OutOfRangeError: the commands do not move (nothing to measure a response from), or
            ``delay_known`` is outside :data:`BOUNDS`.
    """
    cmd_times, sample_times = np.asarray(cmd_times, float), np.asarray(sample_times, float)
    commands, feedback = np.asarray(commands, float), np.asarray(feedback, float)
    key = _fit_key(cmd_times, commands, sample_times, feedback, delay_known, skip, max_samples)
    if key in _FITS:
        _FITS.move_to_end(key)
        return _FITS[key]
    out = _fit_response(cmd_times, commands, sample_times, feedback, delay_known, skip, max_samples)
    _FITS[key] = out
    if len(_FITS) > FIT_MEMORY:
        _FITS.popitem(last=False)
    return out


# the fit is a pure function of its data: the same probe of the same lab (a study of methods, a
# notebook's dockings, a sweep point's worker) is fitted once a process. Keyed by the data's bytes,
# it can only ever return the fit of those very samples; the Response is frozen.
FIT_MEMORY = 64
_FITS: OrderedDict = OrderedDict()


def _fit_key(*parts) -> bytes:
    h = hashlib.blake2b(digest_size=20)
    for x in parts:
        if isinstance(x, np.ndarray):
            h.update(repr((x.shape, x.dtype.str)).encode())
            h.update(np.ascontiguousarray(x).tobytes())
        else:
            h.update(repr(x).encode())
        h.update(b"|")
    return h.digest()


def _fit_response(cmd_times, commands, sample_times, feedback, delay_known, skip, max_samples) -> Response:
    span = float(np.ptp(commands, axis=0).max()) if len(commands) else 0.0
    if not span > 0.0:
        raise OutOfRangeError("the probe's commanded motion [m or rad]", span, 0.0, None, open_lower=True)
    lo, hi = BOUNDS["delay"]
    if delay_known is not None and not lo <= delay_known <= hi:
        raise OutOfRangeError("delay_known [s]", delay_known, lo, hi)
    stride = max(1, -(-len(sample_times) // max_samples))
    if stride > 1:
        sample_times, feedback = sample_times[::stride], feedback[::stride]
    fitted = sample_times >= sample_times[0] + skip
    moving = [j for j in range(commands.shape[1]) if np.ptp(commands[:, j]) > 0.0]
    tau = _xcorr_delay(cmd_times, commands, sample_times, feedback)
    nyquist = 0.5 / float(np.median(np.diff(cmd_times)))  # (half the loop's rate)
    # a few axes alone, each with its own delay: the platform's is their median (one datagram carries
    # every axis' setpoint, so any axes tell it, and three outvote one that is miswired); then each
    # axis' servo at that delay
    if delay_known is None:
        few = moving if len(moving) <= DELAY_AXES else [moving[round(i * (len(moving) - 1) / (DELAY_AXES - 1))]
                                                        for i in range(DELAY_AXES)]
        delays = [_fit_axis(cmd_times, commands[:, j], sample_times, feedback[:, j], fitted, None, tau,
                            max_bandwidth=nyquist)[2][0] for j in few]
        delay = float(np.median(delays))
    else:
        delay = float(delay_known)
    fits = {j: _fit_axis(cmd_times, commands[:, j], sample_times, feedback[:, j], fitted, delay, delay,
                         max_bandwidth=nyquist) for j in moving}
    lag, bw, zeta, models, share = [], [], [], [], []
    sq, count = 0.0, 0
    for j in range(commands.shape[1]):
        if j not in fits:  # (an axis the probe did not move: nothing tells its servo)
            lag.append(0.0), bw.append(None), zeta.append(0.7), models.append("delay"), share.append(0.0)
            continue
        rss, model, x, res = fits[j]
        r = _response(model, x)
        lag.append(float(r.lag)), bw.append(None if r.bandwidth is None else float(r.bandwidth))
        zeta.append(float(r.damping_ratio)), models.append(model)
        share.append(float(np.sqrt(np.mean(res ** 2)) / (np.std(commands[:, j]) or 1.0)))
        sq, count = sq + rss, count + len(res)

    def one(values):
        return values[0] if all(v == values[0] for v in values) else tuple(values)

    return Response(delay, one(lag), one(bw), one(zeta), float(math.sqrt(sq / max(count, 1))), one(models),
                    tuple(share))


class Probe:
    """The probe motion a tick at a time, and what the fit needs of it: each side's commands and
    joint feedback, for a lab on the network (``rss-pin lab run``) as for the emulated one.

    Args:
        rest: Each side's joints ``[aux, l1..l6]`` at rest, where the probe begins and ends.
        rate: The loop rate [Hz].
        duration: The motion's length [s]; the lab is then held at rest for the longest delay a
            lab may have (:data:`BOUNDS`), so that its answer is all seen.
        seed: Of the motion's phases.
        acceleration: Each side's drives' acceleration limits ``(7,)``: each axis' probe is scaled
            down to stay within half of its limit (the command gate would refuse more).
    """

    def __init__(self, rest: dict, rate: float, duration: float = PROBE_DURATION, seed: int = 0,
                 acceleration: dict | None = None):
        _, s = probe_motion(rate, duration, seed)
        self.offsets = np.concatenate([s, np.zeros(int(math.ceil(BOUNDS["delay"][1] * rate)))])
        peak = float(np.abs(np.diff(self.offsets, 2)).max()) * rate * rate  # the stream's, as the gate sees it
        self.scale = {k: np.minimum(1.0, 0.5 * np.asarray(acceleration[k], float) / peak) if acceleration else
                      np.ones(7) for k in rest}
        self.rest = {k: np.asarray(q, float) for k, q in rest.items()}
        self.dt = 1.0 / rate
        self.k = 0
        self.commands = {k: ([], []) for k in rest}
        self.feedback = {k: ([], []) for k in rest}
        self.wrenches = {k: ([], []) for k in rest}

    def command(self, due: float) -> dict | None:
        """Each side's targets for a time, recorded for the fit.

        Args:
            due: The time the targets are for [s].

        Returns:
            ``{side: [aux, l1..l6]}``, or ``None`` when the probe is over.
        """
        if self.k >= len(self.offsets):
            return None
        if self.k == 0:  # the history before: at rest
            for side, q in self.rest.items():
                for j in range(4, 0, -1):
                    self.commands[side][0].append(due - j * self.dt)
                    self.commands[side][1].append(q.copy())
        out = {}
        for side, q in self.rest.items():
            out[side] = q + self.offsets[self.k] * self.scale[side]
            self.commands[side][0].append(due)
            self.commands[side][1].append(out[side])
        self.k += 1
        return out

    def record(self, side: str, t: float, q) -> None:
        """Record a side's joint feedback; a repeated or older stamp is skipped.

        Args:
            side: ``"chaser"`` or ``"target"``.
            t: The feedback's stamp [s].
            q: The joints ``[aux, l1..l6]``.
        """
        times, joints = self.feedback[side]
        if not times or t > times[-1]:
            times.append(float(t))
            joints.append(np.asarray(q, float).copy())

    def record_wrench(self, side: str, t: float, wrench) -> None:
        """Record a side's sensor reading; a repeated or older time is skipped.

        Args:
            side: ``"chaser"`` or ``"target"``.
            t: The time it was read (on the loop's clock) [s].
            wrench: ``[f; tau]`` in {S} [N, N m].
        """
        times, values = self.wrenches[side]
        if not times or t > times[-1]:
            times.append(float(t))
            values.append(np.asarray(wrench, float).copy())

    def sensor_delays(self, responses: dict, lab, hardware: dict, fast: bool = True) -> dict:
        """Each side's sensor delays (:func:`~rss_pin.simulator.sensors.sensor_timing`) from what
        was recorded, through the measured responses.

        Args:
            responses: Each side's :class:`Response` (:meth:`fit`'s).
            lab: The layout.
            hardware: Each side's mounted hardware.
            fast: Whether the sensors sample faster than the loop.

        Returns:
            ``{side: {"delay", "contact_delay", "rms", "signal", "model"}}``; a side with fewer
            than 20 readings is left out.
        """
        from .sensors import sensor_timing

        out = {}
        for side in self.rest:
            wt, wv = self.wrenches[side]
            ct, cq = self.commands[side]
            if len(wt) < 20:
                continue
            keep = [i for i, t in enumerate(wt) if t >= ct[4]]
            out[side] = sensor_timing(lab.side(side), responses[side], np.asarray(ct), np.asarray(cq),
                                      np.asarray(wt)[keep], np.asarray(wv)[keep], hardware[side], self.dt, fast)
        return out

    def fit(self, delay_known: float | None = None) -> dict:
        """Each side's :class:`Response` (:func:`fit_response`) from what was recorded.

        Args:
            delay_known: The delay, when it is known [s].

        Returns:
            ``{side: Response}``.

        Raises:
            OutOfRangeError: No feedback came during the probe, or the probe did not move.
        """
        out = {}
        for side in self.rest:
            ct, cq = self.commands[side]
            ft, fq = self.feedback[side]
            keep = [i for i, t in enumerate(ft) if ct and t >= ct[4]]  # the feedback from the probe's start on
            if len(keep) < 10:
                raise OutOfRangeError(f"{side}'s joint feedback samples during the probe", len(keep), 10, None)
            out[side] = fit_response(ct, np.array(cq), [ft[i] for i in keep], np.array([fq[i] for i in keep]),
                                     delay_known=delay_known, skip=2.5 * self.dt)
        return out


__all__ = ["Probe", "Response", "fit_response", "probe_motion", "replay"]
