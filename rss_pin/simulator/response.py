r"""The lab's response, measured: the drives' transport delay and servo dynamics.

A real lab answers its setpoints after a transport delay and through each drive's servo, neither of
which the loop is told. Before a run the loop measures them from its own commands and the joint
feedback: a short probe motion (:func:`probe_motion`, a multisine of every axis, small enough to
touch nothing) is commanded, and :func:`fit_response` finds the model that best replays the
feedback from the commands,

.. math:: q(t) = S\left(u(t - \tau)\right),

with ``u`` the drives' piecewise-linear command stream, ``tau`` the transport delay and ``S`` a
first-order lag ``T_1`` in series with a second-order response of natural frequency
:math:`\omega_n = 2\pi f_n` and damping ratio :math:`\zeta` -- the same model as the emulated lab's
(:func:`rss_pin._kernels.axes_reached`). Four candidates are fitted (delay alone; with the lag; with
the second order; with both) by least squares, and the simplest whose residual is within
:data:`SIMPLER_WITHIN` of the best is kept, so that noise is not fitted as dynamics.

The loop uses the result twice: the sensors' compensation takes the hardware's motion as the
commanded motion through the measured response (its inertia needs the acceleration the hardware
really has), and the delay compensation takes the measured delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _kernels as _k
from ..errors import OutOfRangeError
from .emulator import _Axes, servo_array

# the probe: a multisine of these frequencies [Hz] (capped below a tenth of the loop rate), each
# component's amplitude the smaller of a position and an acceleration bound, so that the hardware's
# inertia stays small and the motion stays far within every stroke
PROBE_FREQUENCIES = (0.7, 1.3, 2.9, 4.7, 7.1, 11.3, 17.9, 27.1)
PROBE_POSITION = 4e-4  # m (rad on a turntable) per component
PROBE_ACCELERATION = 0.4  # m/s^2 per component
PROBE_DURATION = 1.6  # s
MAX_SAMPLES = 600  # the fit's, at most (a probe at 250 Hz has about 525)
# a more complex model is kept only when it explains the feedback this much better
SIMPLER_WITHIN = 1.15
# the fit's bounds: delay and lag [s], natural frequency [Hz], damping ratio
BOUNDS = {"delay": (0.0, 0.5), "lag": (0.0, 0.1), "bandwidth": (2.0, 500.0), "damping_ratio": (0.15, 3.0)}


@dataclass(frozen=True)
class Response:
    """A lab's response to its commands.

    Attributes:
        delay: Transport delay [s].
        lag: First-order lag [s] (0: none).
        bandwidth: Natural frequency of the second-order response [Hz] (``None``: none).
        damping_ratio: Its damping ratio.
        rms: The fit's residual, RMS over every axis and sample [m or rad] (NaN when not fitted).
        model: Which candidate was kept: ``delay``, ``lag``, ``second-order`` or ``lag+second-order``
            (``told``: not measured, the delay as configured).
    """

    delay: float
    lag: float = 0.0
    bandwidth: float | None = None
    damping_ratio: float = 0.7
    rms: float = math.nan
    model: str = "delay"

    @property
    def servo(self) -> np.ndarray:
        """The servo as the compiled calls take it (:func:`~rss_pin.simulator.emulator.servo_array`)."""
        return servo_array(self.lag, self.bandwidth, self.damping_ratio)

    @property
    def effective_delay(self) -> float:
        r"""The delay the response amounts to at low frequency [s]: :math:`\tau + T_1 + 2\zeta/\omega_n`."""
        second = 0.0 if self.bandwidth is None else 2.0 * self.damping_ratio / (2.0 * math.pi * self.bandwidth)
        return self.delay + self.lag + second

    def as_dict(self) -> dict:
        """The response as plain numbers, for a run's summary.

        Returns:
            ``{"delay", "lag", "bandwidth", "damping_ratio", "rms", "model"}`` [s, s, Hz]; the second
            order's ``None`` without one.
        """
        second = self.bandwidth is not None
        return {"delay": float(self.delay), "lag": float(self.lag),
                "bandwidth": float(self.bandwidth) if second else None,
                "damping_ratio": float(self.damping_ratio) if second else None, "rms": float(self.rms),
                "model": self.model}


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
        commands: ``(n, 7)`` the targets ``[aux, l1..l6]``.
        sample_times: ``(m,)`` increasing times [s]; the servo starts at rest at the first.

    Returns:
        ``(m, 7)`` the joints reached.
    """
    ax = _Axes(response.delay, response.servo, capacity=max(32, len(cmd_times) + 1))
    for t, q in zip(cmd_times, commands, strict=True):
        ax.push(float(t), q)
    out = np.empty((len(sample_times), 7))
    _k.axes_replay(ax.buf, np.asarray(sample_times, float), ax.servo, out)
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


def fit_response(cmd_times, commands, sample_times, feedback, *, delay_known: float | None = None,
                 skip: float = 0.0, max_samples: int = MAX_SAMPLES) -> Response:
    """The lab's response that best replays its ``feedback`` from its ``commands``.

    Args:
        cmd_times: ``(n,)`` the times the targets are for [s], increasing.
        commands: ``(n, 7)`` or ``(n, k)`` targets (the aux and the legs, or any axes).
        sample_times: ``(m,)`` the feedback's times [s], increasing; the servo starts at rest at
            the first.
        feedback: ``(m, 7)`` the joints the lab reported.
        delay_known: The delay, when it is known [s]: only the servo is fitted.
        skip: Samples before ``sample_times[0] + skip`` are replayed but not fitted [s].
        max_samples: At most this many samples are fitted, evenly strided (the replay is exact
            between any two, so a fast loop's probe costs no more than a slow one's).

    Returns:
        The :class:`Response` fitted, from the simplest model up: a lag or a second order (the one
        that explains more), then both, each kept only when it takes the residual down by more than
        :data:`SIMPLER_WITHIN`.

    Raises:
        OutOfRangeError: the commands do not move (nothing to measure a response from), or
            ``delay_known`` is outside :data:`BOUNDS`.
    """
    from scipy.optimize import least_squares  # (its import costs a lab loop, which needs none of it, 0.5 s)

    cmd_times, sample_times = np.asarray(cmd_times, float), np.asarray(sample_times, float)
    commands, feedback = np.asarray(commands, float), np.asarray(feedback, float)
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
    scale = 1.0 / span

    def residual(x, model):
        r = _response(model, x if delay_known is None else [delay_known, *x])
        return ((replay(r, cmd_times, commands, sample_times) - feedback)[fitted] * scale).ravel()

    def fit(model, starts):
        names = _CANDIDATES[model]
        free = names if delay_known is None else names[1:]
        if not free:
            return float(np.sqrt(np.mean(residual([], model) ** 2))), np.array([delay_known])
        bounds = ([BOUNDS[n][0] for n in free], [BOUNDS[n][1] for n in free])
        best = None
        for x0 in starts:
            x0 = np.clip(x0 if delay_known is None else x0[1:], bounds[0], bounds[1])
            sol = least_squares(residual, x0, bounds=bounds, args=(model,), x_scale="jac", xtol=1e-8, ftol=1e-10,
                                diff_step=1e-3, max_nfev=80)
            cost = float(np.sqrt(np.mean(sol.fun ** 2)))
            if best is None or cost < best[0]:
                best = (cost, sol.x)
        x = best[1] if delay_known is None else np.concatenate([[delay_known], best[1]])
        return best[0], x

    # from the simplest up: a servo's part is fitted only while it explains the feedback better
    tau = _xcorr_delay(cmd_times, commands, sample_times, feedback)
    d0 = tau if delay_known is None else delay_known
    fits = {"delay": fit("delay", [[d0]])}
    d1 = float(fits["delay"][1][0])
    fits["lag"] = fit("lag", [[0.5 * d1, 0.5 * d1], [d1, 1e-3]])
    fits["second-order"] = fit("second-order", [[0.5 * d1, 1.4 / (2 * math.pi * max(0.5 * d1, 1e-3)), 0.7],
                                                [d1, 60.0, 0.7]])
    # the lag has one parameter fewer: the second order is taken only when it explains more
    sib = "second-order" if fits["second-order"][0] * SIMPLER_WITHIN < fits["lag"][0] else "lag"
    keep = "delay"
    if fits[sib][0] * SIMPLER_WITHIN < fits["delay"][0]:
        keep = sib
        x = fits[sib][1]
        if sib == "lag":
            start = [x[0], x[1], 60.0, 0.7]
        else:
            start = [x[0], 1e-3, x[1], x[2]]
        fits["lag+second-order"] = fit("lag+second-order", [start])
        if fits["lag+second-order"][0] * SIMPLER_WITHIN < fits[sib][0]:
            keep = "lag+second-order"
    cost, x = fits[keep]
    r = _response(keep, x)
    return Response(float(r.delay), float(r.lag), None if r.bandwidth is None else float(r.bandwidth),
                    float(r.damping_ratio), float(cost * span), keep)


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
