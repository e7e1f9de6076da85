r"""The calibration touch: a slow press of the probe on the face that gives the contact estimator
its prior, a tick at a time, for the emulated lab (:meth:`~rss_pin.simulator.loop.Docking.calibrate`)
and the network's (``rss-pin lab run``).

The chaser's plate, under position control, approaches the face along its normal (``approach``
m/s, then ``press`` m/s from 5 mm before the nominal contact) until the sensed normal force reaches
``press_force``, oscillates its penetration by ``amplitude`` of the pressed depth at ``frequency``
for ``cycles`` periods (so that stiffness, damping and the meeting point are all seen), and backs
off, coming to rest. The target's plate holds. At the end every sample in contact goes to the estimator,
its penetration and rate smoothed, and the estimator chooses its law
(:meth:`~rss_pin.simulator.delay.ContactEstimator.choose_law`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .delay import linear_rms

# a gentle start and stop keeps the hardware's inertia out of the readings [m/s^2]
EASE = 0.25
NEAR = 0.005  # m before the nominal contact: from here the approach slows to the press speed
QUIET_TICKS = 25  # ticks out of contact that end the retreat
# the touch's penetration is smoothed over this long before its rate is taken [s]: a stiff contact
# pressed to its force moves microns, and the encoders' noise differenced over one tick would swamp
# its rate (a cubic over a window this short follows the oscillation to a part in 1e4)
SMOOTHING = 0.04


class CalibrationTouch:
    """The touch's state between ticks.

    Args:
        docking: The :class:`~rss_pin.simulator.loop.Docking` (its estimator learns; its
            ``_measure`` reads each sample).
        runs: Both sides' loop parts (controllers, compensators, commanded histories) at rest.
        approach: Approach and retreat speed [m/s].
        press: Speed from :data:`NEAR` before the nominal contact [m/s].
        press_force: The sensed normal force that ends the press [N].
        amplitude: The oscillation's amplitude, a fraction of the pressed depth.
        frequency: The oscillation's frequency [Hz].
        cycles: The oscillation's periods.
    """

    def __init__(self, docking, runs, approach: float = 0.05, press: float = 0.002, press_force: float = 150.0,
                 amplitude: float = 0.4, frequency: float = 3.0, cycles: int = 4):
        self.docking, self.runs = docking, runs
        self.approach, self.press, self.press_force = approach, press, press_force
        self.amplitude, self.frequency, self.cycles = amplitude, frequency, cycles
        self.phase, self.d_on, self.d_press, self.t_osc, self.quiet, self.speed = "approach", None, None, 0.0, 0, 0.0
        self.samples = 0
        self.left = False  # whether the probe has left the face on its way out
        self._touched = []  # (t, d, dd, f) of each sample in contact, given to the estimator at the end
        self.t_end = None
        docking._d_prev, docking._dd_last = None, 0.0

    @property
    def done(self) -> bool:
        """Whether the touch has ended (backed off, out of contact)."""
        return self.t_end is not None

    def step(self, smp, t: float, due: float | None = None) -> dict | None:
        """Measure the sample ``smp`` of time ``t`` and plan the next tick.

        Args:
            smp: Both sensors and both platforms' joint feedback
                (:class:`~rss_pin.simulator.emulator.Sample`).
            t: Its time [s].
            due: The time the next targets are for (default ``t + dt``).

        Returns:
            Each side's joints ``[aux, l1..l6]`` for ``due`` (their poses pushed into the
            commanded histories), or ``None`` once the touch has ended.
        """
        d_, est, dt = self.docking, self.docking.estimator, self.docking.dt
        due = t + dt if due is None else due
        d, dd, f_m, n_L = d_._measure(self.runs, smp, t)
        # once the probe has left the face on its way out, a force above the threshold is the
        # compensation's error while the chaser backs off, not contact: one such sample 4 mm off
        # the face took a touch's fit from k 1e5 to 8e4 and its damping from 600 to 60
        touching = f_m > est.threshold and d > -NEAR and not self.left
        if self.phase in ("retreat", "stop") and not touching:
            self.left = True
        if touching:
            self._touched.append((t, d, dd, f_m))
            self.samples += 1
            if self.d_on is None:
                self.d_on = d
        if self.phase == "approach":
            want = self.approach if d < -NEAR else self.press
            if touching and f_m >= self.press_force:
                self.phase, self.d_press = "oscillate", d
        if self.phase == "oscillate":
            w = 2 * math.pi * self.frequency
            want = self.amplitude * (self.d_press - self.d_on) * w * math.cos(w * self.t_osc)
            self.t_osc += dt
            if self.t_osc >= self.cycles / self.frequency:
                self.phase = "retreat"
        if self.phase == "retreat":
            want = -self.approach
            self.quiet = self.quiet + 1 if not touching else 0
            if self.quiet > QUIET_TICKS:
                self.phase = "stop"
        if self.phase == "stop":  # clear of the face: brought to rest, so that a move can start from there
            want = 0.0
            if self.speed == 0.0:
                self.t_end = t
                return None
        self.speed = want if self.phase == "oscillate" else self.speed + float(np.clip(want - self.speed, -EASE * dt,
                                                                                      EASE * dt))
        ch = self.runs["chaser"]
        # the chaser's plate moves along -n (into the face); the target's holds
        twists = {"chaser": np.concatenate([ch.T_0L.rotation @ (-self.speed * n_L), np.zeros(3)]),
                  "target": np.zeros(6)}
        out = {}
        for s, r in self.runs.items():
            res = r.ctl.step_twist(twists[s])
            out[s] = np.concatenate([[res.aux], res.legs])
            r.cmd.push(due, pin.SE3(r.ctl.Rw, r.ctl.pw))
        return out

    def _learn(self) -> None:
        """Give the estimator every sample in contact: with the penetration's rate over each tick,
        or from a zero-lag smoothing of each stretch of consecutive samples (:data:`SMOOTHING`),
        whichever the linear law fits better. Through the encoders' noise the smoothing wins; on a
        noise-free lab the rate over each tick is the law's own."""
        from scipy.signal import savgol_filter  # (imported where used: it is slow to import)

        est, dt = self.docking.estimator, self.docking.dt
        if not self._touched:
            return
        S = np.array(self._touched)
        n = max(5, int(round(SMOOTHING / dt)) | 1)
        smooth = []
        for part in np.split(S, np.flatnonzero(np.diff(S[:, 0]) > 1.5 * dt) + 1):
            _, d, dd, _ = part.T
            if len(part) >= n:
                d, dd = savgol_filter(d, n, 3), savgol_filter(d, n, 3, deriv=1, delta=dt)
            smooth.append(np.column_stack([d, dd]))
        smooth = np.vstack(smooth)
        f = S[:, 3]
        better = linear_rms(smooth[:, 0], smooth[:, 1], f) < linear_rms(S[:, 1], S[:, 2], f)
        d, dd = (smooth[:, 0], smooth[:, 1]) if better else (S[:, 1], S[:, 2])
        for x in zip(d, dd, f, strict=True):
            est.update(*x)

    def result(self) -> dict:
        """Give the estimator the touch's samples, let it choose its law, and say what it found.

        Returns:
            ``{"samples", "stiffness", "damping", "meeting", "law", "exponent", "duration"}``: the samples
            in contact, the estimate, the law chosen and the touch's length [s].
        """
        if self._touched:  # (with the law's choice, up to a second of work: the runtime calls this out of its schedule)
            self._learn()
            self._touched = []
        e = self.docking.estimator
        law = e.choose_law()
        return {"samples": self.samples, "stiffness": e.stiffness, "damping": e.damping, "meeting": e.meeting,
                "law": law["law"], "exponent": law["exponent"], "duration": self.t_end}


__all__ = ["CalibrationTouch"]
