"""The lab runtime's command gate and stop ramp, one platform's seven axes at a time.

:class:`Axes` holds a platform's limits and the stream of commands sent to its drives: it checks
each next command against the position, speed and acceleration limits (the gate), takes it into
the stream, and gives the following error of the drives' feedback against it. :class:`StopRamp`
brings the stream to rest, jerk-limited (ruckig), from wherever it is: every hold's stop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _kernels as _k

AXES = ("aux", "l1", "l2", "l3", "l4", "l5", "l6")
MOTION_TOLERANCE = 1e-6  # of a limit, relative (the gate's and the ramp's rounding)
HISTORY = 64  # commands kept of each platform's stream (the following error's reference)


@dataclass
class Axes:
    """One platform's limits and commanded stream (joints [m, rad], aux first)."""

    name: str
    side: object
    lo: np.ndarray
    hi: np.ndarray
    vmax: np.ndarray
    amax: np.ndarray
    jmax: np.ndarray
    ferr: np.ndarray
    q: np.ndarray = None  # last sent
    v: np.ndarray = field(default_factory=lambda: np.zeros(7))
    a: np.ndarray = field(default_factory=lambda: np.zeros(7))

    def __post_init__(self):
        self.vlim = self.vmax * (1 + MOTION_TOLERANCE) + 1e-9
        self.alim = self.amax * (1 + MOTION_TOLERANCE) + 1e-9
        self.lo_t, self.hi_t = self.lo - 1e-9, self.hi + 1e-9
        self.ferr_min = float(self.ferr.min())
        # the commands sent, the last HISTORY: due times [s] and joints, a ring (how many, where the next goes)
        self.h_t, self.h_q = np.zeros(HISTORY), np.zeros((HISTORY, 7))
        self.ring = np.zeros(2, np.int64)
        self.counts = np.zeros(7, np.int64)  # the last accepted command's encoder counts (what is sent)
        self._want = np.zeros(7)
        if self.side is not None:
            self._zero = np.asarray(self.side.zero_offset, float)
            self._per_unit = np.asarray(self.side.counts_per_unit, float)
        else:  # (a stream without encoders: counts of the positions themselves)
            self._zero, self._per_unit = np.zeros(7), np.ones(7)

    def check(self, q, dt) -> str | None:
        """Why a target cannot follow the sent stream within the limits, if it cannot.

        Args:
            q: The next target ``[aux, l1..l6]``.
            dt: The tick [s].

        Returns:
            ``None`` if its position, velocity and acceleration are within every limit, else the first
            one it passes (the axis, the value and the limit named). NaN never passes.
        """
        if _k.motion_ok(q, self.q, self.v, dt, self.vlim, self.alim, self.lo_t, self.hi_t):  # (False for NaN)
            return None
        v = (q - self.q) / dt
        a = (v - self.v) / dt
        for name, x, lim, tol in (("velocity", v, self.vmax, self.vlim), ("acceleration", a, self.amax, self.alim)):
            bad = ~(np.abs(x) <= tol)  # (True for NaN)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                return f"{self.name} {AXES[k]} {name} {x[k]:.4g} beyond its limit {lim[k]:.4g}"
        out = (q < self.lo_t) | (q > self.hi_t)
        if out.any():
            k = int(np.flatnonzero(out)[0])
            return f"{self.name} {AXES[k]} position {q[k]:.6g} outside [{self.lo[k]:.6g}, {self.hi[k]:.6g}]"
        return None

    def brake(self, dt: float) -> np.ndarray:
        """The stream's next target slowing every axis at just under its acceleration limit.

        It is the fallback of a ramp whose step the gate would refuse: a dead stop would break the limit.

        Args:
            dt: The tick [s].

        Returns:
            The target ``[aux, l1..l6]``, within the position limits.
        """
        v = self.v - np.clip(self.v, -0.999 * self.amax * dt, 0.999 * self.amax * dt)
        return np.clip(self.q + v * dt, self.lo, self.hi)

    def accept(self, q, due: float, dt: float) -> np.ndarray:
        """Take a target into the stream: its position, rate and acceleration, and the history, in one compiled call.

        Args:
            q: The target ``[aux, l1..l6]``.
            due: When it is due [s].
            dt: The tick [s].

        Returns:
            Its encoder counts (:attr:`counts`, which the next call overwrites).
        """
        if self.q is q:
            self.q = q.copy()  # (the stream's own array: written in place)
        _k.stream_accept(q, due, dt, self.q, self.v, self.a, self._zero, self._per_unit, self.counts, self.h_t,
                         self.h_q, self.ring)
        return self.counts

    def following(self, q, t: float) -> tuple[float, int, np.ndarray] | None:
        """The following error of a feedback against the commanded stream, linear between commands.

        Args:
            q: The feedback ``[aux, l1..l6]``.
            t: The time it stands for, the transport delay taken off [s].

        Returns:
            ``(max |q - want|, the first axis beyond its limit or -1, want)``, ``want`` overwritten by the
            next call; ``None`` before the stream begins.
        """
        found, worst, k = _k.stream_error(t, self.h_t, self.h_q, self.ring, q, self.ferr, self._want)
        return (worst, k, self._want) if found else None


class StopRamp:
    """A jerk-limited stop (ruckig, velocity interface) of one platform from its commanded state."""

    def __init__(self, ax: Axes, dt: float):
        from ruckig import ControlInterface, InputParameter, OutputParameter, Ruckig

        self.r, self.inp, self.out = Ruckig(7, dt), InputParameter(7), OutputParameter(7)
        i = self.inp
        i.control_interface = ControlInterface.Velocity
        i.current_position = ax.q.tolist()
        i.current_velocity = np.clip(ax.v, -ax.vmax, ax.vmax).tolist()
        i.current_acceleration = np.clip(ax.a, -0.999 * ax.amax, 0.999 * ax.amax).tolist()
        i.target_velocity = [0.0] * 7
        i.target_acceleration = [0.0] * 7
        i.max_velocity, i.max_acceleration, i.max_jerk = ax.vmax.tolist(), (0.999 * ax.amax).tolist(), ax.jmax.tolist()
        self.done = self.failed = False
        self.dt = dt

    def step(self, ax: Axes) -> np.ndarray:
        """The ramp's next target, or the axis's own braking where ruckig refuses the state.

        Args:
            ax: The platform's stream.

        Returns:
            The target ``[aux, l1..l6]``, within the position limits.
        """
        from ruckig import Result

        if not (self.done or self.failed):
            res = self.r.update(self.inp, self.out)
            if res in (Result.Working, Result.Finished):
                q = np.asarray(self.out.new_position)
                self.out.pass_to_input(self.inp)
                self.done = res == Result.Finished
                return np.clip(q, ax.lo, ax.hi)
            self.failed = True  # ruckig refused the state: the axis' own braking (Axes.brake) instead
        if self.failed:
            q = ax.brake(self.dt)
            self.done = not np.any(q != ax.q)
            return q
        return ax.q.copy()


__all__ = ["AXES", "HISTORY", "MOTION_TOLERANCE", "Axes", "StopRamp"]
