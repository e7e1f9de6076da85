r"""One control tick: (sensor ->) spacecraft -> strategy -> QP -> legs.

:class:`Controller` keeps the run's state -- aux position, payload pose in {0}, hexapod pose in
{C}, leg lengths -- and one warm-started QP. Each tick:

1. the commanded payload twist ``t`` (of {P}, in {0}; from :meth:`Controller.step_twist`, or from
   the spacecraft under the sensed wrench in :meth:`Controller.step`);
2. the strategy's aux rate (:mod:`rss_pin.solvers`), from the tick context;
3. the QP (:mod:`rss_pin.solvers.qp`): aux rate, leg rates and command scale ``s`` within every
   limit, the payload twist exactly ``s t``;
4. the new state, exactly: the aux advances by its rate, the payload pose by ``s t`` (constant
   twist over the tick), the hexapod pose is what joins the two, and its leg lengths come from
   closed-form IK. The QP is linear; its leg bounds are shifted by the exact step's second-order
   difference from it, predicted from the last ticks, and a final exact check of every stroke,
   cone and speed holds the platform still (``saturated``) rather than ever let an out-of-limit
   command out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _kernels as _k
from ..errors import OutOfRangeError, UnreachablePoseError
from ..platform.kinematics import check_pose
from ..platform.model import Platform
from ..spatial import as_finite, in_range, matrix_to_rpy
from .spacecraft import DEFAULT_INERTIA, DEFAULT_MASS, Spacecraft

ACCEL_MARGIN = 0.995  # of the acceleration limits the QP may use
BRAKE_MARGIN = 0.99  # ... and a braking tick (its first step's second-order difference is the least known)
BRAKE_ITERATIONS = 3  # a braking tick's plans, each corrected by what the exact step's legs missed


def _limits(value, field: str):
    """``(7,)`` positive finite limits, or ``None``."""
    if value is None:
        return None
    x = as_finite(value, field, (7,))
    if not (x > 0).all():
        k = int(np.flatnonzero(~(x > 0))[0])
        raise OutOfRangeError(f"{field}[{k}]", float(x[k]), 0.0, None, open_lower=True)
    return x


def _state_view(attr: str, what: str) -> property:
    """A read-only property of the controller's state array ``attr``."""
    return property(lambda self: getattr(self, attr), doc=f"{what} (a read-only view, updated in place each tick).")


@dataclass
class TickResult:
    """The outcome of a tick (SI units, twists ``[v; w]``).

    ``legs``: commanded lengths l1..l6; ``aux``/``aux_rate``: aux position and rate; ``p``/``R``:
    pose of {P} in {C} (``plat_offset`` relative to neutral, ``[x y z roll pitch yaw]``);
    ``ee_position``/``ee_rotation``: the payload ({P}) in {0}; ``twist``: the payload twist applied
    (``scale * command``); ``e``, ``ws_plat``, ``ws_aux``: the strategy's error and the workspace
    ratios; ``saturated``: the command could not be met in full.
    """

    legs: np.ndarray
    aux: float
    aux_rate: float
    p: np.ndarray
    R: np.ndarray
    ee_position: np.ndarray
    ee_rotation: np.ndarray
    twist: np.ndarray
    command: np.ndarray
    scale: float
    e: float
    ws_plat: float
    ws_aux: float
    saturated: bool
    platform: Platform

    @property
    def plat_offset(self) -> np.ndarray:
        return self.platform.offset_from_pose(self.p, self.R)

    @property
    def ee_rpy(self) -> np.ndarray:
        return matrix_to_rpy(self.ee_rotation)


class Controller:
    """Aux/hexapod allocation for one platform at tick ``dt``.

    Args:
        platform: The platform.
        strategy: A strategy name (``rss_pin.solvers.STRATEGIES``) or instance.
        dt: Tick [s].
        aux: Initial aux position [m or rad].
        offset: Initial pose offset of {P} from neutral in {C} ``[x y z roll pitch yaw]``.
        margin: Stroke kept free at both ends of every leg [m].
        speed_margin: Fraction of the leg and aux speed limits the QP may use.
        spacecraft: Dynamics for :meth:`step` (default: zero-g :class:`Spacecraft`, 500 kg).
        com: Position of the spacecraft's centre of mass in {P} [m].
        impose: Impose the strategy's aux rate (scaled with the command) instead of following it
            softly -- how the paper ran its strategies (its step 2: the aux rate is taken out of
            the platform's velocity); the QP then cannot move the aux to rescue the command.
        acceleration: ``(7,)`` acceleration limits of the aux and the legs [m/s^2 or rad/s^2]
            (``None``: none). Each tick's rates then lie within ``a dt`` of the last tick's, and a
            leg or the aux never moves faster towards the end of its band than it can stop in
            (``sqrt(2 a d)``); a command that needs more is scaled down (``saturated``). The QP
            uses ``ACCEL_MARGIN`` of them (its rates are the exact step's to first order).
        jerk: ``(7,)`` jerk limits [m/s^3 or rad/s^3] that the stopping distance allows for
            (``v^2 / 2a + v a / 2j``), with ``acceleration``.

    The state after the last tick, read-only: :attr:`aux` [m or rad], :attr:`pw`, :attr:`Rw` (the
    payload {P} in {0}), :attr:`p`, :attr:`R` (the plate {P} in {C}), :attr:`joints`. The four
    arrays are views of the controller's context, updated in place each tick: copy them to keep a
    tick's values (a :class:`TickResult` holds copies).
    """

    def __init__(self, platform: Platform, strategy="workspace", dt: float = 1e-3, *, aux: float = 0.0,
                 offset=None, margin: float = 0.005, speed_margin: float = 0.98, spacecraft=None,
                 com=(0.0, 0.0, 0.3), impose: bool = False, acceleration=None, jerk=None):
        from ..solvers import AllocationQP, Strategy, TickContext, make_strategy

        dt = in_range(dt, "dt", 0.0, 1.0, open_lower=True)
        # a margin of half the stroke or a zero speed would leave no motion at all
        margin = in_range(margin, "margin", 0.0, 0.49 * float(platform.stroke.min()))
        speed_margin = in_range(speed_margin, "speed_margin", 0.0, 1.0, open_lower=True)
        self.platform = P = platform
        self.dt = dt
        self.margin = margin
        self.speed_margin = speed_margin
        self.strategy = strategy if isinstance(strategy, Strategy) else make_strategy(strategy)
        aux = float(aux)
        if not P.aux.lower <= aux <= P.aux.upper:
            raise UnreachablePoseError("aux position", aux, P.aux.lower, P.aux.upper,
                                       "m" if P.aux.kind == "prismatic" else "rad")
        self.aux_rate = 0.0
        p, R = P.pose_from_offset(np.zeros(6) if offset is None else offset)
        check_pose(P, p, R)
        pw, Rw = P.world_pose(aux, p, R)
        self.spacecraft = spacecraft if spacecraft is not None else Spacecraft(
            dt, M=np.diag([DEFAULT_MASS] * 3 + list(DEFAULT_INERTIA)))
        self.com = as_finite(com, "com", (3,))
        Mz = float(P.aux.axis @ self.spacecraft.M[3:, 3:] @ P.aux.axis)
        self.ctx = TickContext(platform=P, dt=dt, mass=self.spacecraft.M[0, 0] if P.aux.kind == "prismatic" else Mz)
        self.hard = self.strategy.hard or impose
        self.qp = AllocationQP(hard=self.hard)
        self._vaux = speed_margin * P.aux.velocity
        self._geo = _k.pack_geometry(P, margin, speed_margin, dt)
        self._no_legs = np.zeros(6)
        self._accel, self._jerk = _limits(acceleration, "acceleration"), _limits(jerk, "jerk")
        if self._accel is not None:  # the QP's rates are linear, the exact step's differ at second order
            self._accel = ACCEL_MARGIN * self._accel
        # the tick's context in one array (rss_pin._kernels, X_*) that the compiled calls fill in
        # place; the context's arrays and the rate tracking are views of it
        X = self._X = np.zeros(_k.X_SIZE)
        # the state: the aux in X, the poses' read-only views updated in place each tick (the
        # properties below; copy them to keep them)
        X[_k.X_Q] = aux
        self._pw, self._Rw = X[_k.X_PW:_k.X_PW + 3], X[_k.X_RW:_k.X_RW + 9].reshape(3, 3)
        self._p, self._R = X[_k.X_P:_k.X_P + 3], X[_k.X_R:_k.X_R + 9].reshape(3, 3)
        _k.store_pose(X, pw, Rw, p, R)
        for view in (self._pw, self._Rw, self._p, self._R):
            view.flags.writeable = False
        self._q = X[_k.X_Q:_k.X_Q + 7]  # [aux, l1..l6]
        self._lb, self._ub = X[_k.X_LB:_k.X_LB + 7], X[_k.X_UB:_k.X_UB + 7]  # the state's rate bounds
        self._lbq, self._ubq = X[_k.X_LBQ:_k.X_LBQ + 7], X[_k.X_UBQ:_k.X_UBQ + 7]  # ... this tick's QP's
        self._Rc = X[_k.X_RC:_k.X_RC + 9].reshape(3, 3)
        self._g = X[_k.X_G:_k.X_G + 3]
        self._yaw = X[_k.X_YAW:_k.X_YAW + 4]
        self._rates = X[_k.X_RT:_k.X_RT + 7]  # the last tick's aux and leg rates (exact, from the positions)
        self._lin_err = X[_k.X_LE:_k.X_LE + 6]  # the next step's exact leg rates minus its linear ones, predicted
        self._err_last, self._err_valid = X[_k.X_EL:_k.X_EL + 6], False  # the last step's, measured
        c = self.ctx
        c.p, c.R = self._p, self._R
        c.lengths, c.J_inv = X[_k.X_L:_k.X_L + 6], X[_k.X_J:_k.X_J + 36].reshape(6, 6)
        c.aux_share, c.twist_share = X[_k.X_SH:_k.X_SH + 6], X[_k.X_U:_k.X_U + 6]
        self._linear = np.zeros(6)
        self._delta = np.zeros(6)  # the exact step's second-order leg error, when it left the band (accept_into's)
        # with acceleration limits, the QP's rate bounds lie within them (rss_pin._kernels.accel_bounds):
        # within a dt of the last rates, and no faster towards the end of a band [lo, hi] than stops in
        # it -- the stopping distance v^2 / 2a + v (a / 2j + dt) (the acceleration's ramp, and this
        # tick's own step); where that leaves nothing (the last tick already could not stop in time),
        # the position and speed bounds win. Packed: [a, band lo, band hi, b = dt + a / 2j].
        self._acc = np.zeros(28)
        if self._accel is not None:
            b = dt + (np.zeros(7) if self._jerk is None else self._accel / (2.0 * self._jerk))
            self._acc[:] = np.concatenate([self._accel, np.r_[P.aux.lower, P.length_min + margin],
                                           np.r_[P.aux.upper, P.length_max - margin], b])
        self._e = None
        self._refresh()
        self.strategy.reset(self.ctx)
        self.t = 0.0

    # -- state -> context ---------------------------------------------------------------------
    def _refresh(self, computed: bool = False):
        """Fill the context from the state: Jacobian, shares, QP bounds, interval, ratios (already
        in the context array when ``computed``: :func:`_kernels.accept_into` wrote them)."""
        X, c = self._X, self.ctx
        status = X[_k.X_ST] if computed else _k.tick_state_into(self.aux, self.pw, self.p, self.R, self._geo, X)
        if status:
            check_pose(self.platform, self.p, self.R)  # raises, naming the leg
        c.aux, c.aux_rate = self.aux, self.aux_rate
        c.lo, c.hi, c.h, c.ws_plat, c.ws_aux = X[_k.X_LO:_k.X_WSA + 1].tolist()

    @property
    def joints(self) -> np.ndarray:
        """``[aux, l1..l6]`` now (a copy) [m or rad]."""
        return self._q.copy()

    @property
    def aux(self) -> float:
        """The aux position now [m or rad]."""
        return float(self._X[_k.X_Q])

    pw = _state_view("_pw", "The payload {P}'s position in {0}")
    Rw = _state_view("_Rw", "The payload {P}'s orientation in {0}")
    p = _state_view("_p", "The plate {P}'s position in {C}")
    R = _state_view("_R", "The plate {P}'s orientation in {C}")

    # -- the tick -------------------------------------------------------------------------------
    def step_twist(self, twist) -> TickResult:
        """One tick with a payload twist commanded.

        A command beyond the limits is scaled down and flagged ``saturated``.

        Args:
            twist: The payload twist ``[v; w]`` of {P} in {0} [m/s, rad/s].

        Returns:
            The tick's legs, aux, poses reached, twist applied, scale and flags.

        Raises:
            NonFiniteInputError: ``twist`` is not six finite numbers (nothing moves).
        """
        t = np.asarray(twist, dtype=float)
        if t.shape != (6,):
            t = as_finite(twist, "twist", (6,))
        s, applied, a_rate, braked = self._step(t)
        c = self.ctx
        return TickResult(
            legs=c.lengths.copy(), aux=self.aux, aux_rate=a_rate, p=self.p.copy(), R=self.R.copy(),
            ee_position=self.pw.copy(), ee_rotation=self.Rw.copy(), twist=s * applied, command=t,
            scale=0.0 if braked else s,
            e=c.ws_plat - c.ws_aux if self._e is None else self._e,
            ws_plat=c.ws_plat, ws_aux=c.ws_aux, saturated=braked or s < 1.0 - 1e-9, platform=self.platform)

    def tick(self, twist) -> tuple[bool, float, np.ndarray]:
        """:meth:`step_twist` without its :class:`TickResult`: the simulator loop's call.

        The tick's result is read from the controller after it (:attr:`joints`, ``aux``, ``pw``, ``Rw``).

        Args:
            twist: The payload twist ``[v; w]`` of {P} in {0}, a ``(6,)`` float array.

        Returns:
            ``(saturated, s, applied)``, the payload twist applied being ``s * applied``.

        Raises:
            NonFiniteInputError: ``twist`` is not six finite numbers (nothing moves).
        """
        if twist.shape != (6,):
            twist = as_finite(twist, "twist", (6,))
        s, applied, _, braked = self._step(twist)
        return braked or s < 1.0 - 1e-9, s, applied

    def _step(self, t) -> tuple[float, np.ndarray, float, bool]:
        """The tick of :meth:`step_twist` on the ``(6,)`` array ``t``: ``(s, twist, aux rate,
        braked)``, the payload twist applied ``s * twist``."""
        P, c, X, qp = self.platform, self.ctx, self._X, self.qp
        # the rate bounds (within the acceleration limits), the legs' shifted by the exact step's
        # second-order difference, predicted (see below), the command's share and pre-scale kappa, and
        # the QP filled but for the strategy's rate -- in one compiled call
        finite = _k.prepare_qp(X, t, self._err_valid, self._acc, self._accel is not None, self.dt, qp.A, qp.lb,
                               qp.ub, qp.C, qp.l, qp.u, self.hard)
        if not finite:
            as_finite(t, "twist", (6,))  # raises, naming the entry
        c.twist = t
        rate = float(self.strategy.rate(c))
        if not math.isfinite(rate):
            rate = 0.0
        lb, ub = self._lbq, self._ubq
        # a rate outside what the aux can do this tick means "as far as possible": clip it, so the
        # tracking term never outweighs meeting the command
        rate = min(max(rate, lb[0]), ub[0]) if not self.hard else min(max(rate, -self._vaux), self._vaux)
        qp.set_rate(rate)
        # the exact step: at s = 1 when the solver is within its tolerance of it, else at its s;
        # for a step taken, its context and the rates tracked (below) written in the same call --
        # with the QP's closed form, where the command can be met, in one call (met_accept)
        met, ok, s, a_rate, code = _k.met_accept(qp.H, qp.g, qp.A, qp.lb, qp.ub, qp.C, qp.l[0], qp.u[0], self.hard,
                                                 qp._x, qp._y, qp._zd, t, self._geo, self.dt, self._err_valid, X,
                                                 self._delta)
        if met:
            z = qp.met()
        else:
            z = qp.solve(closed_form=False)
            if z is not None:
                ok, s, a_rate, code = _k.accept_into(t, z, self._geo, self.dt, self._err_valid, X, self._delta)
        tracked = False
        if z is not None:
            tracked = ok
            delta = self._delta if code == 2 else None
            if not ok and delta is not None:
                # the QP is linear in the leg rates: re-solve once with the second-order error just
                # seen taken off the bounds of the legs that would leave their margin band
                kappa = X[_k.X_KAPPA]
                lb2, ub2 = lb.copy(), ub.copy()
                lo_band, hi_band = P.length_min + self.margin, P.length_max - self.margin
                ub2[1:] = np.minimum(ub[1:], (np.maximum(hi_band, c.lengths) - c.lengths - delta) / self.dt)
                lb2[1:] = np.maximum(lb[1:], (np.minimum(lo_band, c.lengths) - c.lengths - delta) / self.dt)
                ub2[1:] = np.maximum(ub2[1:], lb2[1:])
                yaw = (self._yaw[0], X[_k.X_YAWS] / kappa, self._yaw[1], self._yaw[2])
                qp.set(c.aux_share, c.twist_share / kappa, rate, lb2, ub2, yaw)
                z2 = qp.solve()
                if z2 is not None:
                    s2, a2 = min(1.0, max(0.0, float(z2[7]))) / kappa, min(ub[0], max(lb[0], float(z2[0])))
                    ok, new2, _ = self._try(t, s2, a2, z2)
                    if ok:
                        s, a_rate, new = s2, a2, new2
                if not ok:  # backtrack along the first solution: same direction (compiled, one call)
                    lam, state = _k.backtrack(self.aux, self.pw, self.Rw, t, s, a_rate, c.lengths, self._geo)
                    if lam > 0.0:
                        ok, new = True, state
                        s, a_rate = lam * s, lam * a_rate
        braked = None
        if not ok and self._accel is not None and self._rates.any():
            braked = self._brake()
        if braked is not None:  # with acceleration limits: brake, never stop dead
            ok, new, t, s, a_rate = True, braked[0], braked[1], 1.0, braked[2]
            linear = braked[3]
        elif ok and not tracked:  # the legs' rates the QP's linear model gave this step
            linear = self._linear
            np.subtract(s * c.twist_share, a_rate * c.aux_share, out=linear)
        elif not ok:  # solver failure, or no step passes the exact checks: hold still
            s, a_rate = 0.0, 0.0
        self._e = self.strategy.error
        if ok:
            aux0 = self.aux
            if tracked:  # (the state and its context already in X)
                L0 = None
            else:
                L0 = c.lengths.copy()
                X[_k.X_Q] = new[0]
                _k.store_pose(X, *new[1:5])
            self.aux_rate = a_rate
            self._refresh(computed=tracked)
            # the exact step's legs differ from the linear model's at second order: the next
            # tick's bounds are shifted by that difference, extrapolated from this tick's and the
            # last's (it changes smoothly with the twist), so that the exact rates, not only the
            # linear ones, keep the limits -- and a tick at a band's edge needs one QP, not two
            if not tracked:
                # (a braking tick's second-order error is not the smooth run of the ticks before)
                _k.track_rates(self.aux, aux0, c.lengths, L0, self.dt, linear, self._rates, self._lin_err,
                               self._err_last, self._err_valid and braked is None)
            self._err_valid = True
        else:  # held still: only the aux rate changes
            self.aux_rate = c.aux_rate = 0.0
            self._rates[:] = 0.0
            self._lin_err[:] = 0.0
            self._err_valid = False
        self.strategy.observe(c, a_rate)
        self.t += self.dt
        return s, t, a_rate, braked is not None

    def _brake(self):
        """A tick no step of the command can serve, with acceleration limits: every rate goes
        towards zero by as much as its limit allows (a dead stop would break them), and the payload
        moves with the twist those rates give (the legs' planned less the last step's second-order
        difference, so that the exact ones brake as planned). ``(state, twist, aux rate, the legs'
        linear rates)``, or ``None`` if even that step would pass a hard limit."""
        c, dt, a = self.ctx, self.dt, self._accel * (BRAKE_MARGIN / ACCEL_MARGIN)
        want = self._rates - np.clip(self._rates, -a * dt, a * dt)
        r = want.copy()
        r[1:] -= self._lin_err
        Rc = self._Rc
        for _ in range(BRAKE_ITERATIONS):
            u = r[1:] + r[0] * c.aux_share  # l' + a' w = J t_C
            tC = np.linalg.solve(c.J_inv, u)
            t = np.concatenate([Rc @ tC[:3], Rc @ tC[3:]])
            code, _, state = _k.check_step(self.aux, self.pw, self.Rw, t, 1.0, float(r[0]), c.lengths, r[1:], True,
                                           self._geo)
            if code == 1:
                return None
            # the exact step's legs differ from the planned rates at second order: plan again by
            # what they missed, so that the exact rates, not the linear ones, brake at the limits
            miss = want[1:] - (state[5] - c.lengths) / dt
            if np.abs(miss).max() <= 1e-3 * a[1:].min() * dt:
                break
            r[1:] += miss
        return state, t, float(r[0]), r[1:]

    def _try(self, t, s, a_rate, z):
        """Exact state after a step; ``(ok, state, delta)`` with ``delta`` the second-order leg
        error when the step is within every hard limit but leaves the margin band (``z`` the QP's
        solution, or ``None`` for a backtracked step)."""
        use_z = z is not None
        code, delta, state = _k.check_step(self.aux, self.pw, self.Rw, t, s, a_rate, self.ctx.lengths,
                                           z[1:7] if use_z else self._no_legs, use_z, self._geo)
        if code == 0:
            return True, state, None
        return False, None, (delta if code == 2 and use_z else None)

    def step(self, wrench=None, operator_input=None) -> TickResult:
        """One tick driven by the spacecraft dynamics.

        Both wrenches are moved to the centre of mass, in {0}, and summed; the spacecraft's twist
        becomes the payload command. When the tick saturates, the spacecraft's velocity is set to what
        the platform could do (an inelastic stop).

        Args:
            wrench: The external wrench ``F_ext = [f; tau]`` in {S} (torque about the origin of {S}),
                e.g. from :mod:`rss_pin.zerog.payload`.
            operator_input: The operator's attitude-control wrench at the centre of mass, in {0}.

        Returns:
            The tick's legs, aux, poses reached, twist applied, scale and flags.

        Raises:
            NonFiniteInputError: A wrench is not six finite numbers (nothing moves).
        """
        F = np.zeros(6)
        com_w = self.pw + self.Rw @ self.com
        if wrench is not None:
            w = as_finite(wrench, "wrench", (6,))
            S = self.platform.sensor_placement
            R_s = self.Rw @ S.rotation
            p_s = self.pw + self.Rw @ S.translation
            f = R_s @ w[:3]
            F[:3] += f
            F[3:] += R_s @ w[3:] + np.cross(p_s - com_w, f)
        if operator_input is not None:
            F += as_finite(operator_input, "operator_input", (6,))
        v = self.spacecraft.step(F)
        # twist of {P}'s origin from the centre-of-mass twist
        t = np.concatenate([v[:3] + np.cross(v[3:], self.pw - com_w), v[3:]])
        res = self.step_twist(t)
        if res.saturated:
            wv = res.twist[3:]
            com_new = self.pw + self.Rw @ self.com
            self.spacecraft.v = np.concatenate([res.twist[:3] + np.cross(wv, com_new - self.pw), wv])
        return res
