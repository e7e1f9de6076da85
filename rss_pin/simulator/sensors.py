r"""The force/torque sensors' delay behind the motion, measured from the probe.

A sensor's reading is its low-pass filter's output (or its mean over a stream's period): it
stands for the wrench of a while ago, its group delay, which the lab's configuration may not say
and the loop is not told. An unknown delay between a sensor and the joint feedback pairs each
force with a penetration of another time: on a contact of stiffness ``k`` a delay ``tau`` reads as a
damping ``k tau`` too little (1e5 N/m and 1 ms: 100 N s/m, a sixth of a typical mechanism's).

During the probe motion (:class:`~rss_pin.simulator.response.Probe`) nothing touches, so each
sensor reads its hardware's gravity and inertia alone. :func:`sensor_delay` predicts that reading
from the probe's commands -- each axis through its measured response, the plate by forward
kinematics, the hardware's Newton-Euler equations -- and finds the shift of the reading behind the
prediction that explains it best,

.. math:: \tau_s = \arg\min_\tau \sum_k \lVert W(t_k) - P(t_k - \tau) - b \rVert^2,

with ``b`` the sensor's bias. The probe's accelerations of up to 1 m/s^2 give tens of newtons of
inertia, against the sensors' tenths of noise.

That shift is what the compensation of the inertia needs; the contact's pairing needs how long
before its time a reading stands for a force. A sensor read once a tick (the emulated lab's
without a filter) reads the inertia as the compensation times it, and its contact at its time. A
sensor that samples faster than the loop reads the hardware's acceleration as it happens, within
the tick too, through its filter: :func:`sensor_model` predicts that reading from the motion
replayed :data:`FINE` times a tick, through a first-order low-pass or a mean over a window, and
fits the filter and a shift; its group delay is the contact's delay.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..zerog.payload import FastCompensator

# s: the delays sought, against the compensation's own timing of the motion, which is a tick behind it
SENSOR_DELAY_RANGE = (-0.02, 0.03)
# a reading whose varying part is below this many times its residual explains too little to be timed
# (the drives' jitter leaves a residual of a third of it through a light filter: random, it does not
# move the best shift)
SIGNAL_TO_NOISE = 1.5
FINE = 8  # the points a tick at which sensor_model replays the motion
UNRESOLVED = 0.05  # sensor_model's shift is none when the cost varies less than this a quarter tick either side


def _replayed(side, response, cmd_times, commands, times) -> tuple:
    """The plate's poses in {0} the commands reach at ``times`` (each axis through its measured
    response, the plate by forward kinematics) and its body twist over each interval before them
    (the first zero): ``(poses, (m, 6))``."""
    from .emulator import PlateFK
    from .response import replay

    q = replay(response, cmd_times, commands, times)
    fk = PlateFK(side.platform)
    poses = [fk(qi) for qi in q]
    v = np.zeros((len(times), 6))
    for k in range(1, len(times)):
        v[k] = pin.log6(poses[k - 1].actInv(poses[k])).vector / (times[k] - times[k - 1])
    return poses, v


def predicted_wrenches(side, response, cmd_times, commands, times, hardware) -> np.ndarray:
    """The sensor's reading of its hardware at ``times`` under the commands, without contact.

    Args:
        side: The layout's side (:class:`~rss_pin.simulator.lab.Side`).
        response: The side's measured :class:`~rss_pin.simulator.response.Response`.
        cmd_times: ``(n,)`` the commands' times [s].
        commands: ``(n, 7)`` the commanded joints ``[aux, l1..l6]``.
        times: ``(m,)`` increasing times [s].
        hardware: The mounted hardware's :class:`~rss_pin.zerog.payload.PayloadInertia`.

    Returns:
        ``(m, 6)``: the hardware's wrench on the sensor in {S} (no bias), at the twist over the last
        interval and its change since the one before (between the intervals' middles), as the loop's
        compensation takes the commanded motion (:func:`rss_pin._kernels.cmd_motion`): the delay
        measured against it is what the compensation and the contact's pairing need.
    """
    times = np.asarray(times, float)
    poses, v = _replayed(side, response, cmd_times, commands, times)
    comp = FastCompensator(hardware, side.platform.sensor_placement)
    m = len(times)
    out = np.empty((m, 6))
    for k in range(m):
        a = (v[k] - v[k - 1]) / (0.5 * (times[k] - times[k - 2])) if k >= 2 else np.zeros(6)
        out[k] = comp.dynamic_wrench(poses[k].rotation, v[k], a)
    return out


def sensor_delay(side, response, cmd_times, commands, times, wrenches, hardware) -> dict:
    """How long before its time a sensor's reading stands for, from the probe.

    Args:
        side: The layout's side.
        response: The side's measured response.
        cmd_times: ``(n,)`` the probe's commanded times [s].
        commands: ``(n, 7)`` its commanded joints.
        times: ``(m,)`` the readings' times on the loop's clock [s].
        wrenches: ``(m, 6)`` the readings [N, N m].
        hardware: The mounted hardware.

    Returns:
        ``{"delay", "shift", "rms", "signal"}``: the delay [s] (``None`` when the hardware's
        inertia is too small against the residual to time it), the best shift whatever the
        residual [s], the residual and the varying part's RMS [N].
    """
    from scipy.interpolate import CubicSpline
    from scipy.optimize import minimize_scalar

    times = np.asarray(times, float)
    W = np.asarray(wrenches, float)
    P = predicted_wrenches(side, response, cmd_times, commands, times, hardware)
    inner = slice(2, len(times) - 2)  # (the prediction's acceleration needs a sample either side)
    spline = CubicSpline(times[inner], P[inner], axis=0)
    lo, hi = SENSOR_DELAY_RANGE
    keep = (times >= times[2] + hi) & (times <= times[-3] + lo)

    def cost(tau):
        r = W[keep] - spline(times[keep] - tau)
        r = r - r.mean(axis=0)
        return float(np.mean(r * r))

    grid = np.linspace(lo, hi, 31)
    k = int(np.argmin([cost(x) for x in grid]))
    sol = minimize_scalar(cost, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]), method="bounded",
                          options={"xatol": 1e-6})
    tau = float(sol.x)
    rms = float(np.sqrt(sol.fun))
    varying = P[keep] - P[keep].mean(axis=0)
    signal = float(np.sqrt(np.mean(varying * varying)))
    return {"delay": tau if signal > SIGNAL_TO_NOISE * rms else None, "shift": tau, "rms": rms, "signal": signal}


def _fine_wrenches(side, response, cmd_times, commands, t0: float, t1: float, h: float, hardware):
    """The hardware's wrench on the sensor as it happens, on a grid of step ``h`` over ``[t0, t1]``:
    ``(grid, (n, 6))``, the twist and acceleration by central differences of the replayed poses."""
    grid = t0 + h * np.arange(int(np.floor((t1 - t0) / h)) + 1)
    poses, v = _replayed(side, response, cmd_times, commands, grid)  # (v over each interval)
    comp = FastCompensator(hardware, side.platform.sensor_placement)
    n = len(grid)
    out = np.zeros((n, 6))
    for k in range(1, n - 1):
        out[k] = comp.dynamic_wrench(poses[k].rotation, 0.5 * (v[k] + v[k + 1]), (v[k + 1] - v[k]) / h)
    out[0], out[-1] = out[1], out[-2]
    return grid, out


def _lowpass(x: np.ndarray, h: float, T: float) -> np.ndarray:
    """A first-order low-pass of time constant ``T`` of samples ``h`` apart (``T = 0``: none)."""
    if T <= 0.0:
        return x
    from scipy.signal import lfilter

    a = math.exp(-h / T)
    return lfilter([1.0 - a], [1.0, -a], x, axis=0, zi=np.outer([a], x[0]))[0]


def _window_mean(x: np.ndarray, h: float, w: float) -> np.ndarray:
    """The mean over the last ``w`` seconds of samples ``h`` apart (``w`` of less than a sample: none)."""
    n = int(round(w / h))
    if n <= 1:
        return x
    c = np.cumsum(np.vstack([np.repeat(x[:1], n, axis=0), x]), axis=0)
    return (c[n:] - c[:-n]) / n


def sensor_model(side, response, cmd_times, commands, times, wrenches, hardware, dt: float) -> dict:
    """What a sensor that samples faster than the loop does to the wrench, from the probe.

    The reading is modelled as the hardware's wrench as it happens (:data:`FINE` points a tick),
    through a first-order low-pass of time constant ``T`` or a mean over the last ``w`` seconds,
    then shifted by ``tau``; both filters and every shift in :data:`SENSOR_DELAY_RANGE` are tried.

    Args:
        side: The layout's side.
        response: The side's measured response.
        cmd_times: ``(n,)`` the probe's commanded times [s].
        commands: ``(n, 7)`` its commanded joints.
        times: ``(m,)`` the readings' times on the loop's clock [s].
        wrenches: ``(m, 6)`` the readings [N, N m].
        hardware: The mounted hardware.
        dt: The loop's period [s].

    Returns:
        ``{"filter", "time", "shift", "delay", "rms", "resolved"}``: ``"lowpass"`` or ``"mean"``, its
        time constant or window [s], the shift [s], the group delay (the contact's delay) [s], the
        residual [N], and whether the readings resolve the shift (else it is taken as none).
    """
    from scipy.optimize import minimize_scalar

    times = np.asarray(times, float)
    W = np.asarray(wrenches, float)
    lo, hi = SENSOR_DELAY_RANGE
    h = dt / FINE
    grid, P = _fine_wrenches(side, response, cmd_times, commands, times[0], times[-1], h, hardware)
    keep = (times >= times[0] + hi + 4.0 * dt) & (times <= times[-1] + lo)
    Wk = W[keep] - W[keep].mean(axis=0)

    def cost(Y, tau):
        r = np.column_stack([np.interp(times[keep] - tau, grid, Y[:, j]) for j in range(6)])
        r = Wk - (r - r.mean(axis=0))
        return float(np.mean(r * r))

    def best_shift(Y):
        taus = np.linspace(lo, hi, 51)
        c = [cost(Y, x) for x in taus]
        k = int(np.argmin(c))
        sol = minimize_scalar(lambda x: cost(Y, x), bounds=(taus[max(k - 1, 0)], taus[min(k + 1, 50)]),
                              method="bounded", options={"xatol": 1e-6})
        return float(sol.x), float(sol.fun)

    found = []
    for kind, apply, span in (("lowpass", _lowpass, 4.0 * dt), ("mean", _window_mean, 2.0 * dt)):
        def of(x, apply=apply):
            return best_shift(apply(P, h, x))[1]

        xs = np.linspace(0.0, span, 17)
        c = [of(x) for x in xs]
        k = int(np.argmin(c))
        sol = minimize_scalar(of, bounds=(xs[max(k - 1, 0)], xs[min(k + 1, 16)]), method="bounded",
                              options={"xatol": 1e-5})
        x = float(sol.x)
        Y = apply(P, h, x)
        tau, c = best_shift(Y)
        # the discrete filters' own group delays: a/(1 - a) h for the low-pass, (n - 1) h / 2 for
        # the mean over n points
        if kind == "lowpass":
            a = math.exp(-h / x) if x > 0.0 else 0.0
            own = a / (1.0 - a) * h
        else:
            own = 0.5 * max(int(round(x / h)) - 1, 0) * h
        # a shift the readings cannot resolve (the cost within UNRESOLVED of its least a quarter
        # tick either side: drives without a servo move piecewise linearly, and a mean over the
        # tick reads each change of speed whole, wherever in the tick it falls) is taken as none
        flat = min(cost(Y, tau + e) for e in (-0.25 * dt, 0.25 * dt)) <= (1.0 + UNRESOLVED) * c
        found.append({"filter": kind, "time": x, "shift": 0.0 if flat else tau, "delay": own if flat else tau + own,
                      "rms": math.sqrt(c), "resolved": not flat})
    return min(found, key=lambda f: f["rms"])


def sensor_timing(side, response, cmd_times, commands, times, wrenches, hardware, dt: float, fast: bool) -> dict:
    """A sensor's delays, from the probe: the inertia's (:func:`sensor_delay`) and the contact's
    (a sensor read once a tick reads it at the inertia's; one that samples faster through its
    filter, :func:`sensor_model`).

    Args:
        side: The layout's side.
        response: The side's measured response.
        cmd_times: ``(n,)`` the probe's commanded times [s].
        commands: ``(n, 7)`` its commanded joints.
        times: ``(m,)`` the readings' times on the loop's clock [s].
        wrenches: ``(m, 6)`` the readings [N, N m].
        hardware: The mounted hardware.
        dt: The loop's period [s].
        fast: Whether the sensor samples faster than the loop (a lab's does; the emulated lab's
            without a filter is read once a tick).

    Returns:
        ``{"delay", "contact_delay", "rms", "signal", "model"}``: the inertia's and the contact's
        delays [s] (``None`` when the prediction does not explain the readings), the tick
        prediction's residual and the varying part [N], and :func:`sensor_model`'s fit (``None``
        for a sensor read once a tick).
    """
    tick = sensor_delay(side, response, cmd_times, commands, times, wrenches, hardware)
    model = sensor_model(side, response, cmd_times, commands, times, wrenches, hardware, dt) if fast else None
    explained = tick["signal"] > SIGNAL_TO_NOISE * (model["rms"] if fast else tick["rms"])
    return {"delay": tick["shift"] if explained else None,
            "contact_delay": (model["delay"] if fast else tick["shift"]) if explained else None,
            "rms": tick["rms"], "signal": tick["signal"], "model": model}


__all__ = ["predicted_wrenches", "sensor_delay", "sensor_model", "sensor_timing"]
