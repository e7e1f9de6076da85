r"""The allocation QP shared by every strategy: one ``proxsuite.proxqp.dense.QP`` per run.

Variables ``z = [a', l'_1..l'_6, s]``: aux rate, leg rates, and the command scale ``s``.

* Equality (velocity conserved): the legs move exactly as the commanded payload twist ``t``,
  scaled by ``s``, minus what the aux motion already provides,

  .. math:: l' + a'\,w - s\,u = 0, \qquad u = J^{-1} T^\top t,\quad w = J^{-1} T^\top c_{aux},

  with ``J^{-1}`` the hexapod's inverse Jacobian, ``T = blockdiag(R_C, R_C)`` and ``c_aux`` the
  payload twist per unit aux rate. A *hard* strategy adds ``a' - s r = 0``.
* Bounds: each leg within ``[l_min + margin, l_max - margin]`` after the tick and within its
  speed limit, the aux within its position and speed limits, ``0 <= s <= 1``; and one inequality,
  the plate's yaw within its limit after the tick (its rate is linear in ``a'`` and ``s``).
* Cost: ``w_a (a' - r)^2 + eps |l'|^2 - W_s s`` (``r`` the strategy's rate; a soft strategy only).
  ``W_s`` dominates, so ``s = 1`` -- the command met exactly -- whenever the bounds allow; else the
  command keeps its direction and shrinks to the largest feasible ``s``.

The QP is built once, then ``update()``-d and warm-started each tick. A tick whose command can be
met is solved in closed form: with ``s = 1`` the equality leaves one free variable, the aux rate,
and the optimum is a parabola's minimum clamped to the interval the bounds leave it
(:func:`rss_pin._kernels.qp_met`, taken when the Karush-Kuhn-Tucker conditions of the whole QP
certify it, in a microsecond). proxsuite solves the ticks where the command must shrink, and any
tick the closed form does not certify.
"""

from __future__ import annotations

import numpy as np
import proxsuite

from rss_pin import _kernels as _k

N = 8
_WA, _EPS, _ETA, _WS = 1.0, 1e-4, 1.0, 1e3


ACCEPT_RESIDUAL = 1e-6
# proxsuite's inner iterations per outer one (its default, 1500, let one degenerate tick run for
# 200 x 1500 iterations, a second); a warm-started tick needs a handful
MAX_ITER_IN = 100
INFEASIBLE = "infeasible (checked before the solve)"
MET = "solved in closed form: the command met, s = 1 (rss_pin._kernels.qp_met)"
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_MAX_ITER = proxsuite.proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED


class AllocationQP:
    """One warm-started proxsuite QP for a run; :meth:`solve` returns ``z`` or ``None`` on failure."""

    def __init__(self, hard: bool, eps_abs: float = 1e-10):
        self.hard = hard
        self.n_eq = 7 if hard else 6
        self.H = np.diag([_WA, *([_EPS] * 6), _ETA])
        if hard:
            self.H[0, 0] = _EPS
        self.g = np.zeros(N)
        self.g[-1] = -_WS
        self.A = np.zeros((self.n_eq, N))
        self.A[:6, 1:7] = np.eye(6)
        self.b = np.zeros(self.n_eq)
        self.lb = np.zeros(N)
        self.ub = np.ones(N)
        self.C = np.zeros((1, N))
        self.l = np.zeros(1)
        self.u = np.zeros(1)
        qp = proxsuite.proxqp.dense.QP(N, self.n_eq, 1, True)
        qp.settings.eps_abs = eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        qp.settings.max_iter = 200
        qp.settings.max_iter_in = MAX_ITER_IN
        # z = 0 is always feasible (s = 0 holds still), so infeasibility is never the answer; the
        # default detection threshold (1e-4) reports it falsely on warm-started saturated ticks
        qp.settings.eps_primal_inf = 1e-14
        qp.settings.eps_dual_inf = 1e-14
        # must be set before init(): proxsuite 0.8 crashes if changed between init() and solve()
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self.qp = qp
        self._initialised = False
        # the closed form's solution and its multipliers, the certificate (rss_pin._kernels.qp_met)
        self._x, self._y, self._zd = np.zeros(N), np.zeros(self.n_eq), np.zeros(1 + N)
        self.status = None

    def set(self, w, u, rate, lb, ub, yaw=(0.0, 0.0, -1e9, 1e9)) -> None:
        """Fill this tick's problem (see the module docstring).

        Args:
            w: The leg rates per unit aux rate, ``J^-1 T^T c_aux`` (6,).
            u: The leg rates of the commanded twist, ``J^-1 T^T t`` (6,).
            rate: The strategy's aux rate.
            lb: The lower bounds of ``[aux rate, leg rates]``.
            ub: The upper bounds.
            yaw: The plate's yaw rate per unit aux rate and per unit ``s``, and its bounds.
        """
        f = float
        _k.qp_rows(self.A, self.lb, self.ub, self.C, self.l, self.u, np.asarray(w, f), np.asarray(u, f), 1.0,
                   np.asarray(lb, f), np.asarray(ub, f), *(f(y) for y in yaw), self.hard)
        self.set_rate(f(rate))

    def set_rate(self, rate: float) -> None:
        """The strategy's rate into a problem filled but for it: the cost's term, or the hard equality's row.

        Args:
            rate: The strategy's aux rate.
        """
        if self.hard:
            self.A[6, 7] = -rate
        else:
            self.g[0] = -_WA * rate

    def met(self) -> np.ndarray:
        """Take the problem set as solved in closed form (its solution in ``_x``).

        proxsuite is still set up on the run's first problem.

        Returns:
            The solution: the problem's own array, which the next solve writes.
        """
        if not self._initialised:
            self.qp.init(self.H, self.g, self.A, self.b, self.C, self.l, self.u, self.lb, self.ub)
            self._initialised = True
        self.status = MET
        return self._x

    def solve(self, closed_form: bool = True):
        """Solve the problem set by :meth:`set`.

        Args:
            closed_form: Try the closed form first; ``False`` when it is already known not to hold.

        Returns:
            ``z`` (8,), or ``None`` if the problem is infeasible or proxsuite did not solve it.
        """
        qp = self.qp
        # the command met (s = 1) leaves one free variable, the aux rate: its clamped parabola is the
        # optimum when the KKT conditions hold there -- exact, without an iteration. proxsuite then
        # warm-starts from its own last solution, ticks old: on the allocation scenarios' saturated
        # ticks its iterations stay within what they were when it solved every tick (sweep-z: a
        # median of 0-8, its cap reached 4-5 times in 227-282 ticks, from run to run of either)
        if closed_form and _k.qp_met(self.H, self.g, self.A, self.lb, self.ub, self.C, self.l[0], self.u[0],
                                     self.hard, self._x, self._y, self._zd):
            return self.met().copy()
        # with the acceleration limits the box may exclude every point of the equality (no
        # s >= 0 is then reachable): said at once, where proxsuite would iterate to its cap
        if not _k.qp_feasible(self.A, self.lb, self.ub, self.C, self.l[0], self.u[0], self.hard, ACCEPT_RESIDUAL):
            self.status = INFEASIBLE
            return None
        if not self._initialised:
            qp.init(self.H, self.g, self.A, self.b, self.C, self.l, self.u, self.lb, self.ub)
            self._initialised = True
        else:
            qp.update(g=self.g, A=self.A, C=self.C, l=self.l, u=self.u, l_box=self.lb, u_box=self.ub)
        qp.solve()
        info = qp.results.info
        self.status = info.status
        if self.status == _SOLVED:
            return qp.results.x
        # at the iteration cap with the constraints met (to ACCEPT_RESIDUAL, in m/s): the point is
        # feasible and near-optimal -- on a tick whose rate bounds all lie away from zero (the
        # acceleration limits), proxsuite's last digits of s converge slowly. The caller's exact
        # step checks every limit again.
        if self.status == _MAX_ITER and info.pri_res <= ACCEPT_RESIDUAL:
            return qp.results.x
        return None

    def solve_reference(self, solver: str = "daqp"):
        """The same problem through ``qpsolvers.solve_qp``, rebuilt each call (for tests).

        The default is DAQP, a dual active-set method: an independent algorithm, exact on a problem this
        small.

        Args:
            solver: The ``qpsolvers`` solver's name.

        Returns:
            The solution, or ``None``.
        """
        import qpsolvers

        kwargs = {"eps_abs": 1e-10, "eps_rel": 0.0} if solver == "proxqp" else {}
        G = np.vstack([self.C, -self.C])
        h = np.array([self.u[0], -self.l[0]])
        return qpsolvers.solve_qp(self.H, self.g, G, h, self.A, self.b, self.lb, self.ub, solver=solver, **kwargs)
