r"""The emulated sensors' filters: what a force/torque sensor's own signal processing does to the
wrench before the loop reads it.

A lab sets its sensors' low-pass filter (an ATI Net F/T offers cut-offs from 8 Hz to 838 Hz, or
none), and a sensor that streams slower than it samples averages its samples over the period.
Either delays and smooths what the loop reads against the joint feedback it pairs it with.
:class:`SensorFilter` is either, for samples at any times (a sensor's own clock, a late one):

* ``lowpass``: a first-order low-pass of cut-off ``f_c`` (:math:`1/(1 + s/\omega_c)`), or a
  second-order Butterworth (:math:`\omega_c^2/(s^2 + \sqrt 2\,\omega_c s + \omega_c^2)`), of the
  wrench taken linear between samples, solved exactly over each interval;
* ``mean``: the mean over the last ``window`` seconds, each sample weighted by the part of its
  interval inside it (the first one's cut at the window's edge), so that a sample's share is its
  time's: a hardware's acceleration, a change of speed over an interval, then sums to the change
  of speed over the window whatever the samples' times.

Its group delay at low frequency, :attr:`SensorFilter.group_delay`, is ``1/omega_c`` (first
order), ``sqrt(2)/omega_c`` (Butterworth) or half the window.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _kernels as _k
from ..errors import ConfigError

KINDS = ("lowpass", "mean")
CUTOFF_RANGE = (1.0, 5000.0)  # Hz


def filter_spec(value, key: str, path, rate: float) -> dict | None:
    """The checked form of a sensor filter's configuration.

    Args:
        value: ``None`` (no filter), ``"mean"`` (the mean over a loop period), a cut-off in Hz (a
            first-order low-pass), or a mapping ``{kind: lowpass, cutoff: Hz, order: 1 | 2}`` or
            ``{kind: mean, window: s}``.
        key: The configuration's key, for errors.
        path: The configuration's file, for errors.
        rate: The loop rate [Hz] (the mean's default window is its period).

    Returns:
        ``None`` or ``{"kind", "cutoff", "order", "window"}``.

    Raises:
        ConfigError: The value is of no such form, or out of its range.
    """
    if value is None:
        return None
    if value == "mean":
        value = {"kind": "mean"}
    elif isinstance(value, int | float) and not isinstance(value, bool):
        value = {"kind": "lowpass", "cutoff": value}
    if not isinstance(value, dict) or value.get("kind") not in KINDS or not set(value) <= {"kind", "cutoff", "order",
                                                                                            "window"}:
        raise ConfigError(path, key, value, "must be null, mean, a cut-off in Hz, {kind: lowpass, cutoff: Hz, "
                                            "order: 1 | 2} or {kind: mean, window: s}")
    out = {"kind": value["kind"], "cutoff": None, "order": None, "window": None}
    if out["kind"] == "lowpass":
        fc = value.get("cutoff")
        lo, hi = CUTOFF_RANGE
        if isinstance(fc, bool) or not isinstance(fc, int | float) or not lo <= fc <= hi:
            raise ConfigError(path, f"{key}.cutoff", fc, f"must be a cut-off within {lo:g}..{hi:g} Hz")
        order = value.get("order", 1)
        if order not in (1, 2) or isinstance(order, bool):
            raise ConfigError(path, f"{key}.order", order, "must be 1 (first order) or 2 (Butterworth)")
        out.update(cutoff=float(fc), order=int(order))
    else:
        window = value.get("window", 1.0 / rate)
        if isinstance(window, bool) or not isinstance(window, int | float) or not 0.0 < window <= 1.0:
            raise ConfigError(path, f"{key}.window", window, "must be within (0, 1] s")
        out["window"] = float(window)
    return out


class SensorFilter:
    """A sensor's filter of a wrench (or any channels), sampled at any increasing times.

    Args:
        spec: :func:`filter_spec`'s mapping.
        channels: How many channels it filters.
        rate: The fastest the samples come [Hz]: the mean holds as many as its window spans.
    """

    def __init__(self, spec: dict, channels: int = 6, rate: float = 10000.0):
        self.spec = spec
        self.kind = spec["kind"]
        self.channels = channels
        self._t = None
        self._u = np.zeros(channels)
        if self.kind == "lowpass":
            wc = 2.0 * math.pi * spec["cutoff"]
            self._servo = (1.0 / wc, 0.0, 0.7) if spec["order"] == 1 else (0.0, wc, 1.0 / math.sqrt(2.0))
            self._z = np.zeros((channels, 4))  # [y1 - u, y2 - u, y2', the input's slope] a channel
            self._M = {}
        else:
            self.window = spec["window"]
            capacity = int(math.ceil(self.window * rate)) + 3
            self._x = np.zeros((capacity, channels))
            self._ends, self._spans = np.full(capacity, -math.inf), np.zeros(capacity)
            self._h_last = None
            self._k = 0

    @property
    def group_delay(self) -> float:
        """The filter's delay at low frequency [s]."""
        if self.kind == "mean":
            return 0.5 * self.window
        lag, omega, zeta = self._servo
        return lag + (2.0 * zeta / omega if omega else 0.0)

    def _matrix(self, h: float) -> np.ndarray:
        M = self._M.get(h)
        if M is None:
            if len(self._M) > 64:
                self._M.clear()
            M = self._M[h] = np.asarray(_k.servo_step_matrix(*self._servo, h)).T.copy()
        return M

    def update(self, t: float, x) -> np.ndarray:
        """Take the sample ``x`` of time ``t`` and give the filter's output then.

        The first sample starts the filter at rest on it.

        Args:
            t: Its time [s], after the last sample's.
            x: The channels' values.

        Returns:
            The filtered channels (an array of the filter's own, written by the next update).
        """
        x = np.asarray(x, float)
        if self._t is None:
            self._t, self._u = t, x.copy()
            if self.kind == "mean":
                self._h_last = 0.0
                self._x[:] = x
                self._ends[:] = t
                self._spans[:] = 0.0
                self._spans[0] = 1.0
                self._out = x.copy()
            else:
                self._out = x.copy()
            return self._out
        h = t - self._t
        if not h > 0.0:
            raise ValueError(f"a sensor sample at {t!r} s, not after the last one's {self._t!r} s")
        if self.kind == "lowpass":
            z = self._z
            z[:, 3] = (x - self._u) / h
            z[:] = z @ self._matrix(h)
            omega = self._servo[1]
            np.add(x, z[:, 1] if omega else z[:, 0], out=self._out)
        else:
            # a sample's interval runs between the middles of its interval and the last one's
            end, span = t - 0.5 * h, 0.5 * (h + self._h_last) if self._h_last else h
            self._k = (self._k + 1) % len(self._spans)
            self._ends[self._k], self._spans[self._k], self._x[self._k] = end, span, x
            w = np.clip(self._ends - np.maximum(self._ends - self._spans, end - self.window), 0.0, None)
            np.dot(w / w.sum(), self._x, out=self._out)
            self._h_last = h
        self._t, self._u = t, x.copy()
        return self._out
