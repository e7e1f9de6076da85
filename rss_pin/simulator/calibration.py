r"""The calibration touch: a slow press of the probe on the face that gives the contact estimator
its law, a tick at a time, for the emulated lab (:meth:`~rss_pin.simulator.loop.Docking.calibrate`)
and the network's (``rss-pin lab run``).

The chaser's plate, under position control, moves along the face's normal; the target's holds.
Both auxes hold where they stand (:func:`touch_strategy`): an aux that re-centred its hexapod
against the legs, each axis through its own servo, would slide the reached plate along the face.

1. **Approach** at ``approach`` m/s, braking at :data:`EASE` so that it is down to the ``press``
   speed :data:`NEAR` before the nominal contact (the motion already commanded but not yet reached,
   the measured response's delay, counted in). While it moves at the press speed the sensed
   normal force is all residual (the compensation's error, the sensors' noise): its spread sets
   the onset's threshold.
2. **Press** at the press speed until the onset: the force above that threshold on
   :data:`ONSET_TICKS` samples running, each above the last. The press then slows as the force
   rises, to meet ``press_force`` without overshoot (a speed that the local stiffness and the
   response's delay allow), and stops. It is steered by the mean of its last
   :data:`SQUEEZE_TICKS` forces, within a dead band of :data:`SQUEEZE_SPREAD` times the residual's
   spread (a lab's jitter flips the residual each tick), and is stopped where it stands after
   :data:`SQUEEZE_TIME`.
3. **Oscillate** the penetration by ``amplitude`` of the pressed depth at ``frequency`` for
   ``cycles`` periods (so that the spring, the damping and the meeting point are all seen): the
   probe never leaves the face.
4. **Retreat** and stop clear of the face.

The touch stops and backs off, and :attr:`CalibrationTouch.failure` says why, when no onset comes
within :data:`MAX_TRAVEL` past the nominal contact (a target not mounted, a sensor stuck), the
force reaches ``max_force`` (a face stiffer than the press speed allows), or the platform cannot
carry the probe towards the face with its aux held (its commands saturated for
:data:`STUCK_TICKS` ticks running). At the end every sample in
contact goes to the estimator, its penetration and rate smoothed where that fits better, and the
estimator fits the law (:meth:`~rss_pin.simulator.estimator.ContactEstimator.fit`).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pinocchio as pin

from .estimator import linear_rms

EASE = 0.25  # m/s^2: a gentle start and stop keeps the hardware's inertia out of the readings
NEAR = 0.005  # m before the nominal contact: from here on at the press speed
MAX_TRAVEL = 0.010  # m past the nominal contact: a touch that finds no face by then stops
QUIET_TICKS = 25  # ticks out of contact that end the retreat
ONSET_FORCE = 5.0  # N: the onset's threshold, at least
ONSET_SPREAD = 6.0  # ... and this many robust standard deviations of the residual force at the press speed
ONSET_TICKS = 3  # samples above it, each above the last, that make the onset
FREE_TIME = 0.4  # s: the press's first samples, whose residual force sets the onset's threshold
PRESS_CONTROL = 4.0  # the pressing slows with a time constant of this many of the response's delays
SQUEEZE_TOLERANCE = 0.02  # the press stops this close to its force, a fraction of it
# ... or this many robust standard deviations of the residual force at the press speed, if more:
# the residual that a lab's jitter leaves would otherwise flip the press's direction every tick
SQUEEZE_SPREAD = 3.0
SQUEEZE_TICKS = 3  # the press is steered by the mean force over this many samples running
SQUEEZE_TIME = 3.0  # s: a press that has not settled on its force by then is stopped where it is
STUCK_TICKS = 10  # ticks running whose motion towards the face the platform could not carry out
# the touch's penetration is smoothed over this long before its rate is taken [s]: a stiff contact
# pressed to its force moves microns, and the encoders' noise differenced over one tick would swamp
# its rate (a cubic over a window this short follows the oscillation to a part in 1e4)
SMOOTHING = 0.04


def touch_strategy():
    """The touch's allocation: the aux held, the hexapod alone pressing (:class:`~rss_pin.solvers.Hold`).

    Returns:
        A new :class:`~rss_pin.solvers.Hold`.
    """
    from ..solvers import Hold

    return Hold()


class CalibrationTouch:
    """The touch's state between ticks.

    Args:
        docking: The :class:`~rss_pin.simulator.loop.Docking` (its estimator learns; its
            ``_measure`` reads each sample; its ``response`` gives the drives' delay).
        runs: Both sides' loop parts (controllers, compensators, commanded histories) at rest.
        approach: Approach and retreat speed [m/s].
        press: Speed from :data:`NEAR` before the nominal contact to the onset [m/s].
        press_force: The sensed normal force that ends the press [N].
        amplitude: The oscillation's amplitude, a fraction of the pressed depth.
        frequency: The oscillation's frequency [Hz].
        cycles: The oscillation's periods.
        max_force: The sensed normal force at which the touch backs off at once [N] (default four
            times ``press_force``; keep it well within the sensors' range).
    """

    def __init__(self, docking, runs, approach: float = 0.05, press: float = 0.002, press_force: float = 150.0,
                 amplitude: float = 0.4, frequency: float = 3.0, cycles: int = 4, max_force: float | None = None):
        self.docking, self.runs = docking, runs
        self.approach, self.press, self.press_force = approach, press, press_force
        self.max_force = 4.0 * press_force if max_force is None else float(max_force)
        self.amplitude, self.frequency, self.cycles = amplitude, frequency, cycles
        self.lead = docking.motion_delay + docking.dt  # the motion commanded, not yet reached
        self.phase, self.d_on, self.t_osc, self.quiet, self.speed, self.still = "approach", None, 0.0, 0, 0.0, 0.0
        self.f_press, self.d_press = 0.0, 0.0  # the force and penetration pressed to
        self.samples = 0
        self.failure = None  # why the touch gave up, or None
        self.left = False  # whether the probe has left the face on its way out
        self.contacts = 0  # the times the force rose above the onset's threshold from below
        self._free = []  # the residual force at the press speed, before the onset
        self._recent = deque(maxlen=int(round(0.5 / docking.dt)))  # (t, d, dd, f) before the onset
        self._rising = []
        self._above = False
        self._touched = []  # (t, d, dd, f) of each sample in contact, given to the estimator at the end
        self._k_local = None
        self._squeezed = deque(maxlen=SQUEEZE_TICKS)  # the press's last sensed forces
        self.t_squeeze = 0.0  # how long it has pressed towards its force [s]
        self.stuck = 0  # ticks running whose motion towards the face saturated
        self._commands = {s: ([], []) for s in runs}  # each side's commanded joints and their times
        self.t_end = None
        docking.reset_rate()

    @property
    def done(self) -> bool:
        """Whether the touch has ended (backed off, out of contact)."""
        return self.t_end is not None

    @property
    def residual_spread(self) -> float:
        """The robust standard deviation of the sensed normal force at the press speed, before the
        onset: what the compensation leaves [N] (0 until five samples)."""
        if len(self._free) < 5:
            return 0.0
        f = np.asarray(self._free)
        return 1.4826 * float(np.median(np.abs(f - np.median(f))))

    @property
    def onset_force(self) -> float:
        """The sensed normal force above which the press counts as touching [N]."""
        if len(self._free) < 5:
            return ONSET_FORCE
        return max(ONSET_FORCE, float(np.median(self._free)) + ONSET_SPREAD * self.residual_spread)

    def _fail(self, why: str) -> None:
        self.failure = self.failure or why
        self.phase = "retreat"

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
        d_, dt = self.docking, self.docking.dt
        due = t + dt if due is None else due
        d, dd, f_m, n_L = d_._measure(self.runs, smp, t)
        if f_m >= self.max_force and self.phase != "retreat":
            self._fail(f"the sensed force reached {f_m:.0f} N, the touch's limit of {self.max_force:.0f} N "
                       f"(a face too stiff for its press speed of {self.press * 1e3:g} mm/s)")
        threshold = self.onset_force
        above = f_m > threshold
        if above and not self._above and not self.left and self.phase != "approach":
            self.contacts += 1  # (a second one is a bounce)
        self._above = above
        if self.phase == "approach":
            ahead = d + self.speed * self.lead
            brake = math.sqrt(self.press ** 2 + 2.0 * EASE * max(0.0, -NEAR - ahead))
            want = min(self.approach, brake)
            if self.speed <= self.press + 1e-12 and ahead >= -NEAR:
                self.phase = "press"
        if self.phase == "press":
            want = self.press
            self._recent.append((d_.force_time(t, smp), d, dd, f_m))
            if self.d_on is None:
                self._rising = self._rising + [f_m] if above and (not self._rising or f_m > self._rising[-1]) else []
                if len(self._rising) >= ONSET_TICKS:
                    self.d_on = d
                    self.phase = "squeeze"
                    # the samples since the force left the residual's spread belong to the contact
                    self._touched = [x for x in self._recent if x[3] > d_.estimator.threshold and x[1] > d - NEAR]
                    self._recent.clear()
                else:
                    if len(self._recent) * dt <= FREE_TIME:
                        self._free.append(f_m)
                    if d > MAX_TRAVEL:
                        self._fail(f"no contact found within {MAX_TRAVEL * 1e3:g} mm past the nominal contact "
                                   f"(the sensed force stayed below {threshold:.3g} N)")
        if self.phase == "squeeze":
            self._squeezed.append(f_m)
            self.t_squeeze += dt
            want = self._squeeze(t, d, float(np.mean(self._squeezed)))
            self.still = self.still + dt if want == 0.0 and self.speed == 0.0 else 0.0
            if self.still > self.lead + dt:  # still for as long as the motion in flight takes: pressed
                self.phase, self.f_press, self.d_press = "oscillate", f_m, d
            elif self.t_squeeze > SQUEEZE_TIME:  # (never pressing on without end: stopped, then pressed)
                want = 0.0
                if self.speed == 0.0 and f_m > threshold:
                    self.phase, self.f_press, self.d_press = "oscillate", f_m, d
                elif self.speed == 0.0:
                    self._fail(f"the press did not settle on its force of {self.press_force:g} N in "
                               f"{SQUEEZE_TIME:g} s, and stopped out of contact")
        if self.phase in ("squeeze", "oscillate") and f_m > d_.estimator.threshold and not self.left:
            self._touched.append((d_.force_time(t, smp), d, dd, f_m))
            self.samples += 1
        if self.phase == "oscillate":
            w = 2 * math.pi * self.frequency
            # the pressed depth, by the force and the local stiffness (never more than the press
            # travelled: a stiffening face's tangent is steeper than its secant)
            depth = min(self.f_press / self._k_local, max(0.0, self.d_press - self.d_on)) if self._k_local else 0.0
            # ... and never so deep that the force would pass half-way from the pressed force to the
            # touch's limit (a press that overshot, on a face too stiff for the motion in flight)
            if self._k_local:
                depth = min(depth, 0.5 * (self.max_force - self.f_press) / (self.amplitude * self._k_local))
            want = self.amplitude * depth * w * math.cos(w * self.t_osc)
            self.t_osc += dt
            if self.t_osc >= self.cycles / self.frequency:
                self.phase = "retreat"
        if self.phase == "retreat":
            want = -self.approach
            touching = f_m > d_.estimator.threshold and d > -NEAR
            if not touching:
                self.left = True
            # (a touch that gave up backs off to before the nominal contact, whatever it felt)
            clear = not touching and (self.failure is None or d < -NEAR)
            self.quiet = self.quiet + 1 if clear else 0
            if self.quiet > QUIET_TICKS:
                self.phase = "stop"
        if self.phase == "stop":  # clear of the face: brought to rest, so that a move can start from there
            want = 0.0
            if self.speed == 0.0:
                self.t_end = t
                return None
        if self.phase in ("oscillate", "squeeze"):
            self.speed = want
        else:
            self.speed += float(np.clip(want - self.speed, -EASE * dt, EASE * dt))
        ch = self.runs["chaser"]
        # the chaser's plate moves along -n (into the face); the target's holds
        twists = {"chaser": np.concatenate([ch.T_0L.rotation @ (-self.speed * n_L), np.zeros(3)]),
                  "target": np.zeros(6)}
        out = {}
        for s, r in self.runs.items():
            res = r.ctl.step_twist(twists[s])
            if s == "chaser" and self.phase in ("approach", "press"):
                self.stuck = self.stuck + 1 if res.saturated and self.speed > 0.0 else 0
                if self.stuck >= STUCK_TICKS:  # (a touch that cannot go on never presses on without end)
                    self._fail(f"the {r.side.platform.name} platform cannot carry the probe further towards the "
                               f"face with its aux held (its commands saturated {-d * 1e3:.1f} mm before the "
                               "nominal contact)")
            out[s] = np.concatenate([[res.aux], res.legs])
            r.cmd.push(due, pin.SE3(r.ctl.Rw, r.ctl.pw), out[s])
            self._commands[s][0].append(due)
            self._commands[s][1].append(out[s])
        return out

    def _predicted(self, times) -> np.ndarray:
        """The penetration the touch's own commands reach at ``times``, through each side's measured
        response (:func:`~rss_pin.simulator.response.replay`, axis by axis) and the plates' forward
        kinematics: free of the encoders' noise, which a stiff contact's microns would drown in."""
        from .emulator import PlateFK
        from .response import replay

        d_, lab = self.docking, self.docking.lab
        poses = {}
        for s in self.runs:
            ct, cq = self._commands[s]
            q = replay(d_.responses[s], np.asarray(ct), np.asarray(cq), np.asarray(times))
            side = lab.side(s)
            fk = PlateFK(side.platform)
            poses[s] = [side.T_L0 * fk(qi) * side.platform.sensor_placement for qi in q]
        ch, tg = lab.chaser, lab.target
        tip = ch.point_S + d_.tip_offset
        return np.array([float((Tt.act(tg.point_S) - Tc.act(tip)) @ (Tt.rotation @ tg.normal_S))
                         for Tc, Tt in zip(poses["chaser"], poses["target"], strict=True)])

    def _squeeze(self, t: float, d: float, f: float) -> float:
        """The press's speed after the onset: what meets ``press_force`` as the force rises at the
        local stiffness (the force over the penetration since the onset), slowing with a time
        constant of :data:`PRESS_CONTROL` delays, the motion already commanded counted in; negative
        (backing off) when the motion in flight has pressed past it."""
        pts = np.array([(x[1], x[3]) for x in self._touched]).reshape(-1, 2) if self.speed > 0.0 else ()
        if len(pts) >= 3:
            # the upper part of the force's rise, while it still rises: a press that has stopped
            # spans no penetration, and a slope fitted to its noise would be anything
            upper = pts[pts[:, 1] >= 0.3 * pts[:, 1].max()]
            D, F = (upper if len(upper) >= 3 else pts).T
            if np.ptp(D) > 0.25 * (pts[:, 0].max() - self.d_on):
                slope = float(np.polyfit(D, F, 1)[0])
                if slope > 0.0:
                    self._k_local = slope
        k = self._k_local
        if k is None:
            return self.press
        coming = k * self.speed * self.lead  # the force the motion in flight will add
        left = self.press_force - f - coming
        if abs(left) <= max(SQUEEZE_TOLERANCE * self.press_force, SQUEEZE_SPREAD * self.residual_spread):
            return 0.0  # (the slowing would take for ever to end)
        # past the force (a stiff face, the motion in flight): back off towards it, as gently
        return float(np.clip(left / (k * PRESS_CONTROL * self.lead), -self.press, self.press))

    def _learn(self) -> dict:
        """Fit the estimator to every sample in contact: with the penetration and its rate over each
        tick as the joint feedback gives them, from a zero-lag smoothing of each stretch of
        consecutive samples (:data:`SMOOTHING`), or as the touch's commands reach them through the
        measured response (their offset from the feedback's taken out), whichever the linear law
        fits best. Through the encoders' noise the commands win; on a noise-free lab the feedback
        is the law's own."""
        from scipy.signal import savgol_filter  # (imported where used: it is slow to import)

        est, dt = self.docking.estimator, self.docking.dt
        S = np.array(self._touched) if self._touched else np.zeros((0, 4))
        if len(S):
            S = S[np.r_[True, np.diff(S[:, 0]) > 0.0]]  # (each sample once, in time)
        if len(S) < 10:
            return est.fit(S[:, 1], S[:, 2], S[:, 3])
        f = S[:, 3]
        candidates = [(S[:, 1], S[:, 2])]
        try:
            dp = self._predicted(S[:, 0])
            grid = np.gradient(dp, S[:, 0])
            dp = dp + float(np.median(S[:, 1] - dp))
            candidates.append((dp, grid))
        except Exception:  # noqa: BLE001 (a prediction that cannot be made leaves the feedback's)
            pass
        n = max(5, int(round(SMOOTHING / dt)) | 1)
        smooth = []
        for part in np.split(S, np.flatnonzero(np.diff(S[:, 0]) > 1.5 * dt) + 1):
            _, d, dd, _ = part.T
            if len(part) >= n:
                d, dd = savgol_filter(d, n, 3), savgol_filter(d, n, 3, deriv=1, delta=dt)
            smooth.append(np.column_stack([d, dd]))
        smooth = np.vstack(smooth)
        candidates.append((smooth[:, 0], smooth[:, 1]))
        d, dd = min(candidates, key=lambda c: linear_rms(c[0], c[1], f))
        return est.fit(d, dd, f)

    def result(self) -> dict:
        """Fit the estimator to the touch's samples and say what it found.

        Returns:
            ``{"samples", "stiffness", "damping", "meeting", "law", "exponent", "duration", "contacts",
            "onset_force", "failure"}``: the samples in contact, the estimate, the law chosen, the
            touch's length [s], how many times it met the face (one: no bounce), the onset's
            threshold [N], and why it gave up (``None``: it did not).
        """
        e = self.docking.estimator
        law = {"law": None, "exponent": None}
        # (up to a second of work: the runtime calls this out of its schedule)
        if self._touched and self.failure is None:
            law = self._learn()
            self._touched = []
            if law["law"] is None:
                self.failure = f"the touch found {self.samples} samples in contact, too few to fit a law"
        return {"samples": self.samples, "stiffness": e.stiffness if e.ready else None,
                "damping": e.damping if e.ready else None, "meeting": e.meeting if e.ready else None,
                "law": law["law"], "exponent": law["exponent"], "duration": self.t_end, "contacts": self.contacts,
                "onset_force": self.onset_force, "failure": self.failure}


__all__ = ["CalibrationTouch"]
