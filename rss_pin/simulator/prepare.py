"""What a docking does before and beside its run: the lab's starting history, the preparation a
real lab needs, and the continuous-time ideal the run is measured against.

:class:`Preparation` is a part of :class:`~rss_pin.simulator.loop.Docking`; each method runs in
an emulated lab of its own, so that no preparation disturbs the run's noise or history:

* :meth:`~Preparation.tare` zeroes the sensors at rest, or :meth:`~Preparation.identify` fits the
  mounted hardware and the biases from an excitation run (``payload: identified``);
* :meth:`~Preparation.measure_response` measures the lab's delay and servo from a probe motion;
* :meth:`~Preparation.calibrate` makes the slow calibration touch that gives the contact
  estimator its prior;
* :meth:`~Preparation.ideal` runs the same two bodies and law without the lab, in continuous time.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import PreparationError
from ..platform.kinematics import ForwardKinematics
from .bodies import advance_pair
from .calibration import CalibrationTouch, touch_strategy
from .contact import pair_geometry
from .emulator import EmulatedLab
from .lab import SIDES
from .orbit import Propagator
from .response import PROBE_DURATION, Probe, Response
from .summary import _closing_rate, contact_start


class Preparation:
    """The preparation and the ideal of :class:`~rss_pin.simulator.loop.Docking` (a part of it:
    these methods read its configuration, layout and helpers)."""

    # -- where the lab starts --------------------------------------------------------------------
    def _start_at_rest(self, lab: EmulatedLab, runs: dict, t0: float = 0.0) -> None:
        """Fill the lab's and the loop's command history with the plates at rest where they are."""
        for s, r in runs.items():
            T = r.plate_target()
            q = self._joints_at(r.side, self.aux0[s], T)
            times = [t0 - j * self.dt for j in range(4, -1, -1)]
            lab.start(s, times, [q] * len(times))
            for t in times:
                r.cmd.push(t, T, q)
        self._prime(lab, t0)

    def _prime(self, lab: EmulatedLab, t0: float) -> None:
        """Two readings before ``t0`` so that the lab's motion and contact rates start from its history."""
        for j in (2, 1):
            lab.sample(t0 - j * self.dt)

    def _prefill(self, lab: EmulatedLab, runs: dict, prop: Propagator) -> None:
        """The command history before ``t = 0``: each plate carrying its spacecraft on its initial
        free motion (the run starts with the chaser already approaching)."""
        dt = self.dt
        m = int(math.ceil(max(self.delay, self.lab_delay) / dt)) + 4
        for s, r in runs.items():
            b = r.body
            times, joints = [], []
            for j in range(m, -1, -1):
                tj = -j * dt
                c, _ = prop.step(b.c, b.v, np.zeros(3), tj) if j else (b.c, b.v)
                R = pin.exp3(b.omega() * tj) @ b.R
                T = r.T_0L * pin.SE3(R, c) * r.T_BP
                times.append(tj)
                joints.append(self._joints_at(r.side, self.aux0[s], T))
                r.cmd.push(tj, T, joints[-1])
            lab.start(s, times, joints)
        self._prime(lab, 0.0)

    # -- preparation -----------------------------------------------------------------------------
    def tare(self, samples: int = 100) -> dict:
        """Zero each sensor at rest with nothing in contact.

        The bias is the mean reading minus the hardware's expected wrench at the measured pose, so that
        the weight is not counted twice and a tare at a tilted pose is as good as one at level.

        Args:
            samples: How many readings to average.

        Returns:
            Each side's bias ``[f; tau]`` in its sensor's frame [N, N m] (also kept in ``bias``).
        """
        lab = self.emulated_lab(1)
        runs = self.new_runs(self.new_bodies(False), self.new_compensators())
        self._start_at_rest(lab, runs)
        acc = {s: np.zeros(6) for s in SIDES}
        for k in range(samples):
            smp = lab.sample(k * self.dt)
            for s, r in runs.items():
                T = r.reached(smp.feedback[s])
                acc[s] += smp.wrench[s] - r.comp.dynamic_wrench(T.rotation, np.zeros(6), np.zeros(6))
        self.bias = {s: acc[s] / samples for s in SIDES}
        return self.bias

    def identify(self, duration: float = 40.0) -> dict:
        """Identify each side's hardware and its sensor's biases from an excitation run.

        The run is the dynamic program of :mod:`~rss_pin.zerog.synthetic`, within the platforms'
        limits, logged from the joint feedback and the sensors, and fitted consistently.

        Args:
            duration: The excitation's length [s].

        Returns:
            Each side's mass (identified and true), centre-of-mass error [m] and biases (also kept in
            ``identification``; the fitted hardware replaces ``hardware``).

        Raises:
            IdentificationError: A log that cannot give a mass.
        """
        from ..zerog.identification import identify_log
        from ..zerog.synthetic import SensorLog, dynamic_program

        lab = self.emulated_lab(2)
        out = {}
        n = int(round(duration / self.dt))
        t = np.arange(n) * self.dt
        q, fk = {}, {}
        for s in SIDES:
            side = self.lab.side(s)
            pw, Rw, _ = dynamic_program(side.platform, duration).poses(t)
            q[s] = np.array([self._joints_at(side, 0.0, pin.SE3(Rw[i], pw[i])) for i in range(n)])
            fk[s] = ForwardKinematics(side.platform)
            lab.start(s, [-2 * self.dt, -self.dt], [q[s][0]] * 2)
        pos, quat, F = ({s: np.empty((n, k)) for s in SIDES} for k in (3, 4, 6))
        for i in range(n):
            for s in SIDES:
                lab.units[s].axes.push(t[i], q[s][i])
            smp = lab.sample(t[i])
            for s in SIDES:
                P = self.lab.side(s).platform
                qf = self.lab.side(s).joints(smp.feedback[s])
                p, R = fk[s].solve(qf[1:], check=False)
                pw_i, Rw_i = P.world_pose(qf[0], p, R)
                qq = pin.Quaternion(Rw_i)
                pos[s][i], quat[s][i], F[s][i] = pw_i, (qq.w, qq.x, qq.y, qq.z), smp.wrench[s]
        for s in SIDES:
            side = self.lab.side(s)
            res = identify_log(SensorLog(t, pos[s], quat[s], F[s]), side.platform.sensor_placement, "consistent")
            self.hardware[s] = res.payload
            self.bias[s] = np.concatenate([res.force_bias, res.torque_bias])
            true = side.hardware
            out[s] = {"mass": res.payload.mass, "mass_true": true.mass,
                      "com_error": float(np.linalg.norm(res.payload.com - true.com)),
                      "force_bias": res.force_bias.tolist(), "torque_bias": res.torque_bias.tolist()}
        self.identification = out
        return out

    def measure_response(self, duration: float = PROBE_DURATION) -> Response:
        """Measure the lab's delay and servo (:mod:`~rss_pin.simulator.response`) and its sensors'
        delay (:mod:`~rss_pin.simulator.sensors`) from a probe motion in the emulated lab: every axis
        of both platforms follows the :class:`~rss_pin.simulator.response.Probe` about where it
        rests (a fraction of a millimetre: nothing touches), and the fits replay the joint feedback
        and the hardware's inertia from the commands. ``delay_known`` fixes the delay; the servo is
        still fitted.

        Args:
            duration: The probe's length [s].

        Returns:
            The chaser's platform's response (each platform's is in ``self.responses``, the sensors'
            delays in ``self.sensing``, their mean in ``self.sensor_delay``).

        Raises:
            PreparationError: The fit is no model of the lab (:meth:`Response.problems`), unless
                ``accept_response`` is set.
        """
        lab = self.emulated_lab(4)
        runs = self.new_runs(self.new_bodies(False), self.new_compensators())
        self._start_at_rest(lab, runs)
        probe = Probe({n: self._joints_at(r.side, self.aux0[n], r.plate_target()) for n, r in runs.items()},
                      1.0 / self.dt, duration, self.config["seed"])
        t = 0.0
        while True:
            smp = lab.sample(t)  # (a fraction of a millimetre: nothing touches)
            for n, r in runs.items():
                probe.record(n, t, r.side.joints(smp.feedback[n]))
                probe.record_wrench(n, t, smp.wrench[n])
            q = probe.command(t + self.dt)
            if q is None:
                break
            for n, r in runs.items():
                lab.command(n, t + self.dt, r.side.counts(q[n]))
            t += self.dt
        responses = probe.fit(self.config["delay_known"])
        # (the emulated lab's sensors are read once a tick without a filter, and sample faster with one)
        self.take_response(responses, probe.sensor_delays(responses, self.lab, self.hardware, lab.fast_sensors))
        return self.response

    def take_response(self, responses: dict, sensing: dict, contact_delay=None) -> None:
        """Keep what the probe measured: each platform's response, each sensor's delay of the
        hardware's inertia and of the contact (:meth:`~rss_pin.simulator.loop.Docking.force_time`).

        Args:
            responses: ``{side: Response}``.
            sensing: ``{side: {"delay", "contact_delay", ...}}``
                (:meth:`~rss_pin.simulator.response.Probe.sensor_delays`).
            contact_delay: The contact's delay, when it is known [s] (default: the sensors' measured one).

        Raises:
            PreparationError: A response is no model of the lab, unless ``accept_response`` is set.
        """
        rate = 1.0 / self.dt
        problems = [f"{self.lab.side(s).platform.name} {p}" for s, r in responses.items() for p in r.problems(rate)]
        if problems and not self.config["accept_response"]:
            raise PreparationError("response", "; ".join(problems) + " (accept_response: true runs on it)")
        self.response_problems = problems
        self.responses = dict(responses)
        self.response = self.responses["chaser"]
        self.sensing = sensing
        delays = [x["delay"] for x in sensing.values() if x["delay"] is not None]
        self.sensor_delay = float(np.mean(delays)) if delays else 0.0
        # each axis's commands delayed to reach the plan as late as its platform's slowest
        # (RunLoop.allocate): the servos' differences then leave the reached plate where planned
        self.alignment = {s: r.effective_delays.max() - r.effective_delays for s, r in self.responses.items()}
        if contact_delay is None:
            delays = [x["contact_delay"] for x in sensing.values() if x.get("contact_delay") is not None]
            contact_delay = float(np.mean(delays)) if delays else self.contact_delay
        self.contact_delay = float(contact_delay)

    def calibrate(self, **touch) -> dict:
        """The calibration touch (:class:`~rss_pin.simulator.calibration.CalibrationTouch`) in the
        emulated lab, before the run.

        Args:
            **touch: The touch's speeds, force and oscillation (its keyword arguments).

        Returns:
            :meth:`~rss_pin.simulator.calibration.CalibrationTouch.result`.

        Raises:
            PreparationError: The touch found no contact within its bounds, backed off at its force
                limit, or did not end in 120 s.
        """
        lab = self.emulated_lab(3)
        runs = self.new_runs(self.new_bodies(False), self.new_compensators(), touch_strategy())
        self._start_at_rest(lab, runs)
        cal = CalibrationTouch(self, runs, **touch)
        t = 0.0
        for _ in range(int(120.0 / self.dt)):
            q = cal.step(lab.sample(t), t)
            if q is None:
                out = cal.result()
                # what no real lab tells: each time the probe met the face, and how fast
                out["truth"] = {"contacts": len(lab.onsets),
                                "onset_speed": max((v for _, v in lab.onsets), default=None)}
                if out["failure"]:
                    raise PreparationError("calibration", out["failure"])
                return out
            for s, r in runs.items():
                lab.command(s, t + self.dt, r.side.counts(q[s]))
            t += self.dt
        raise PreparationError("calibration", "the touch did not end in 120 s")

    # -- the ideal -------------------------------------------------------------------------------
    def ideal(self, duration: float | None = None, start: dict | None = None) -> dict | None:
        """The same two bodies, law and friction without the lab, in continuous time.

        The simulated spacecraft (their inertia tensors, their thrust) with the true law applied to
        their own poses, sub-stepped finely (omega_n h <= 0.002), from the start until they part.
        From ``start`` (:func:`~rss_pin.simulator.summary.contact_start` of a run's log) they
        start as the run had them just before its first contact, under the wrenches the run applied
        besides the contact, tick by tick (the last held): the ideal of the contact the run really
        made, whatever a controller did before it.

        Args:
            duration: How long they may take to touch and part [s] (default: the configuration's).
            start: Where they start: ``{"chaser", "target", "margin"}``, each side
                ``{"position", "rotation", "twist", "wrench"}`` in {L}, ``wrench`` one ``(6,)`` a
                tick from there (the last held), and the restitution measured from there to
                ``margin`` ticks after they part (default: the configuration's start and thrust,
                measured from first touch to parting).

        Returns:
            ``None`` if they never touch, or never part, within the duration; else
            ``{"restitution", "restitution_normal", "after", "lever_chaser", "lever_target",
            "normal"}``: ``e`` of the relative x velocity of the centres and of the closing rate
            along the normal at the contact point (both from the twists before and after, the
            point and the normal of first touch), each spacecraft's twist ``[v; w]`` in {L} after
            the contact, the contact point minus each centre of mass and the direction the chaser
            pushes the target (in {L}) at first touch.
        """
        dt = self.dt
        a, b = (bodies := self.new_bodies(True))["chaser"], bodies["target"]
        prop = Propagator.of(self.config["orbit"], b.c.copy())  # (the run's: the target's start)
        thrust = self.thrust() or {s: np.zeros(6) for s in SIDES}
        held, margin = None, 0
        if start is not None:
            for s, body in bodies.items():
                body.c = np.array(start[s]["position"], float)
                body.R = np.ascontiguousarray(start[s]["rotation"], float)
                body.set_twist(start[s]["twist"])
            # the run's wrenches besides the contact, a tick at a time (the last held after the log)
            held = {s: np.atleast_2d(np.asarray(start[s]["wrench"], float)) for s in SIDES}
            margin = int(start.get("margin", 0))
            twists0 = (a.twist, b.twist)
        geo = pair_geometry(self.lab, self.tip_offset)
        mu = a.mass * b.mass / (a.mass + b.mass)
        k_lin = self.law.stiffness if self.law.law == "linear" else 0.0
        nsub = max(50, int(math.ceil(math.sqrt(k_lin / mu) * dt / 0.002)))
        contact = geo.wrenches(self.law.normal_force, self.law.friction, self.law.slip)
        first, touched, parted = None, False, None
        for k in range(int((self.config["duration"] if duration is None else duration) / dt) + 1):
            if held is not None:
                thrust = {s: w[min(k, len(w) - 1)] for s, w in held.items()}
            cs = geo.state(a, b)
            near = cs.d + abs(cs.dd) * dt > -1e-9
            if near and first is None:
                r_c, r_t, n = cs.x - a.c, cs.x - b.c, -cs.n
                # from a run's state: measured from there, over the window its summary measures
                tw = twists0 if held is not None else (a.twist, b.twist)
                first = (_closing_rate(*tw, r_c, r_t, n), tw[0][0] - tw[1][0], r_c, r_t, n)
            if touched and not near and parted is None:
                parted = k
            if parted is not None and k - parted >= margin:
                dd0, vx0, r_c, r_t, n = first
                if vx0 == 0.0 or dd0 == 0.0:  # (from a state at rest: no restitution to measure)
                    return None
                after = _closing_rate(a.twist, b.twist, r_c, r_t, n)
                return {"restitution": float(-(a.v[0] - b.v[0]) / vx0), "restitution_normal": float(-after / dd0),
                        "after": {"chaser": a.twist.tolist(), "target": b.twist.tolist()},
                        "lever_chaser": r_c.tolist(), "lever_target": r_t.tolist(), "normal": n.tolist()}
            touched = touched or near
            advance_pair(a, b, thrust["chaser"], thrust["target"], dt, nsub if near else 0, prop,
                         contact if near else None)
        return None

    def ideal_of(self, log) -> dict | None:
        """The ideal of the contact a run made (:meth:`ideal` from
        :func:`~rss_pin.simulator.summary.contact_start` of its log).

        Args:
            log: The run's :class:`~rss_pin.simulator.summary.DockLog`.

        Returns:
            :meth:`ideal`'s result, or ``None`` when the run's bodies never touched (or the ideal's
            never part within the configured duration).
        """
        start = contact_start(log, pair_geometry(self.lab, self.tip_offset), self.thrust())
        return None if start is None else self.ideal(start=start)

    def ideal_restitution(self) -> float | None:
        """The ideal's restitution of the relative x velocity of the centres (:meth:`ideal`).

        Returns:
            The restitution (for a central impact, the normal rate's too), or ``None`` if the bodies
            never touch, or never part.
        """
        r = self.ideal()
        return None if r is None else r["restitution"]
