r"""The contact's law, learnt from the sensed force and the reached penetration.

A real docking mechanism's law is not known in advance. :class:`ContactEstimator` fits one to the
calibration touch's samples (:meth:`~ContactEstimator.fit`) among smooth monotone families of the
penetration past the meeting point, :math:`s = d - d_0 > 0`:

* ``linear``: :math:`k s + c \dot s` (Kelvin-Voigt);
* ``power``: :math:`s^n (k + c \dot s)` (Hunt-Crossley, Hertz's ``n = 3/2``; any ``n`` in
  :data:`EXPONENT_RANGE`);
* ``power-viscous``: :math:`k s^n + c \dot s` (a Hertzian spring beside a viscous damper);
* ``stiffening``: :math:`k s + k_3 s^3 + c \dot s` (springs that engage as it goes in);

each unilateral (it never pulls). The meeting point ``d_0`` and the exponent ``n`` are found by
variable projection -- for each, the coefficients by least squares -- continuously within their
ranges, and the family of least Bayesian information criterion is kept, so that a law of fewer
parameters is taken whenever it explains the touch as well. Samples the fit leaves far off (beyond
:data:`TRIM` robust standard deviations) are left out and the law fitted again.

During the run the family, ``n`` and ``d_0`` stay, and the coefficients go on learning
(:meth:`~ContactEstimator.update`, least squares in information form on top of the touch's): only
from samples that the reached geometry puts in contact (``s > 0``) as well as the force, each
weighted down the further its residual lies beyond what the model and the sensors' noise allow
(Huber), and none that lies :data:`REJECT` times beyond (a force no penetration explains). So a few
samples can move neither the meeting point nor the stiffness far; what the model does not explain
passes through to the spacecraft as measured (:mod:`~rss_pin.simulator.delay`).

:attr:`ContactEstimator.theta` is the law as the compiled contact model takes it (``MODEL_A1`` ..
``MODEL_D0`` of ``rss_pin/_core/layout.hpp``).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _kernels as _k

# below this the sensed normal force is not taken as contact by the estimator [N]
CONTACT_THRESHOLD = 2.0
EXPONENT_RANGE = (1.0, 4.0)  # the power families' exponents, sought continuously
MEETING_SEARCH = 0.005  # m: how far before the shallowest sample in contact the meeting point is sought
MAX_SAMPLES = 20000  # samples in contact kept for the fit
EVIDENCE = 10.0  # the BIC by which another family must beat the linear law (Kass and Raftery's "very strong")
TRIM = 5.0  # the fit leaves out samples beyond this many robust standard deviations, then fits again
# the run's robust weights: a residual within max(HUBER_FORCE, HUBER_SHARE of the model's force) counts
# whole, beyond it less (Huber), beyond REJECT times it not at all
HUBER_FORCE = 3.0  # N
HUBER_SHARE = 0.1
REJECT = 10.0
# a run without the calibration touch fits its law once this many samples in contact have come, from
# the nominal geometry (within BOOTSTRAP_NEAR of the nominal contact)
BOOTSTRAP = 20
BOOTSTRAP_NEAR = 0.005  # m
# the model's friction is regularised below this slip [m/s] (as the ideal's law by default)
FRICTION_SLIP = 1e-3
# friction is learnt from samples whose normal force is above this [N] and this share of the largest
# seen, where the sensors' noise is a small part of the tangential force
FRICTION_FORCE = 50.0
FRICTION_SHARE = 0.3
# a tangential force below this share of the normal is the sensors' noise and the reached normal's
# misalignment, not friction
FRICTION_FLOOR = 0.02

# each family's columns and where its coefficients go in the compiled model's theta
FAMILIES = {
    "linear": (_k.MODEL_A1, _k.MODEL_C0),
    "power": (_k.MODEL_AN, _k.MODEL_CN),
    "power-viscous": (_k.MODEL_AN, _k.MODEL_C0),
    "stiffening": (_k.MODEL_A1, _k.MODEL_A3, _k.MODEL_C0),
}
_WITH_EXPONENT = ("power", "power-viscous")


def columns(family: str, s, ds, n: float) -> np.ndarray:
    """The regressors of a family at penetrations past the meeting point and their rates.

    Args:
        family: One of :data:`FAMILIES`.
        s: ``d - d_0`` [m] (positive: in contact).
        ds: Its rate [m/s].
        n: The exponent (power families).

    Returns:
        ``(len(s), p)``: the force is their product with the family's coefficients.
    """
    s, ds = np.atleast_1d(np.asarray(s, float)), np.atleast_1d(np.asarray(ds, float))
    if family == "linear":
        return np.column_stack([s, ds])
    if family == "stiffening":
        return np.column_stack([s, s ** 3, ds])
    sn = np.maximum(s, 0.0) ** n
    return np.column_stack([sn, sn * ds] if family == "power" else [sn, ds])


def linear_rms(d, dd, f) -> float:
    """The residual of the linear law's least-squares fit ``f = k d + c d' + b`` to samples.

    Args:
        d: The penetrations [m].
        dd: Their rates [m/s].
        f: The normal forces [N].

    Returns:
        The residual's RMS [N].
    """
    X = np.column_stack([d, dd, np.ones_like(d)])
    return float(np.sqrt(np.mean((X @ np.linalg.lstsq(X, f, rcond=None)[0] - f) ** 2)))


def _solve(X, f, w=None):
    """Non-negative least squares of scaled columns (their scales differ by orders of magnitude):
    a passive contact's springs and dampers are none of them negative. ``(coef, rss)``."""
    from scipy.optimize import nnls  # (imported where used: it is slow to import)

    if w is not None:
        X, f = X * w[:, None], f * w
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0.0] = 1.0
    coef = nnls(X / scale, f)[0] / scale
    r = X @ coef - f
    return coef, float(r @ r)


def _solve_normal(A, y):
    """``A x = y`` for an information matrix whose columns' scales differ by orders of magnitude
    (Jacobi-scaled); ``None`` if it is singular."""
    D = np.sqrt(np.diag(A))
    if not (D > 0.0).all():
        return None
    try:
        return np.linalg.solve(A / np.outer(D, D), y / D) / D
    except np.linalg.LinAlgError:
        return None


def _fit_family(family: str, d, dd, f, w=None) -> tuple:
    """The family's best ``(rss, d0, n, coef)``: ``d0`` from :data:`MEETING_SEARCH` before the
    shallowest sample to the shallowest 5 % (the encoders' noise scatters the samples about the
    penetration), ``n`` within :data:`EXPONENT_RANGE`, both sought continuously."""
    from scipy.optimize import minimize_scalar  # (imported where used: it is slow to import)

    dmin = float(d.min())
    lo, hi = dmin - MEETING_SEARCH, max(float(np.percentile(d, 5.0)), dmin - 1e-12)

    def rss(d0, n):
        return _solve(columns(family, d - d0, dd, n), f, w)[1]

    # the meeting point: a look on a grid denser near the samples (the residual varies on the scale
    # of the penetrations, microns on a stiff face, over a search of millimetres), then sought
    # continuously between the best point's neighbours
    meetings = np.unique(np.concatenate([hi - np.geomspace(1e-8, max(hi - lo, 2e-8), 24), [lo, hi]]))

    def best_d0(n):
        costs = [rss(x, n) for x in meetings]
        k = int(np.argmin(costs))
        a, b = meetings[max(k - 1, 0)], meetings[min(k + 1, len(meetings) - 1)]
        sol = minimize_scalar(lambda d0: rss(d0, n), bounds=(a, b), method="bounded", options={"xatol": 1e-10})
        return (float(sol.fun), float(sol.x)) if sol.fun <= costs[k] else (float(costs[k]), float(meetings[k]))

    if family not in _WITH_EXPONENT:
        cost, d0 = best_d0(0.0)
        return cost, d0, 0.0, _solve(columns(family, d - d0, dd, 0.0), f, w)[0]
    # the exponent: a coarse look for where to start, then sought continuously about the best
    a, b = EXPONENT_RANGE
    grid = np.linspace(a, b, 13)
    costs = [best_d0(n)[0] for n in grid]
    k = int(np.argmin(costs))
    sol = minimize_scalar(lambda n: best_d0(n)[0], bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]),
                          method="bounded", options={"xatol": 1e-7})
    n = float(sol.x) if sol.fun <= costs[k] else float(grid[k])
    cost, d0 = best_d0(n)
    return cost, d0, n, _solve(columns(family, d - d0, dd, n), f, w)[0]


class ContactEstimator:
    """The contact's law, fitted on the calibration touch and learnt on through the run (see the
    module docstring).

    Args:
        threshold: The sensed normal force at or below which a sample is not contact [N].
    """

    def __init__(self, threshold: float = CONTACT_THRESHOLD):
        self.threshold = threshold
        self.family = None  # until fit
        self.exponent = 0.0  # the power families' n (0: none)
        self.d0 = math.nan
        self.coef = None
        self.A = self.y = None  # the coefficients' information
        self.n = 0  # samples learnt from
        self.rejected = 0  # samples in contact by the geometry that no penetration explains
        self.samples: list[tuple[float, float, float]] = []  # (d, dd, f) in contact, before a fit
        self.deepest = -math.inf  # the deepest penetration in contact seen [m]
        self.friction = 0.0  # Coulomb's coefficient: 0 until a tangential force above the floor is sensed
        self._ratio = 0.0  # the largest tangential-to-normal ratio sensed
        self._f_peak = 0.0  # the largest normal force of those samples [N]
        self.theta = None

    # -- the fit --------------------------------------------------------------------------------
    def fit(self, d=None, dd=None, f=None) -> dict:
        """Fit the law to samples in contact (default: those :meth:`update` has kept).

        Args:
            d: The reached penetrations [m].
            dd: Their rates [m/s].
            f: The sensed normal forces [N].

        Returns:
            ``{"law", "exponent", "meeting", "rms", "samples", "trimmed", "rms_by_law"}``: the family
            kept, its exponent (``None`` for the linear families), the meeting point [m], the residual
            [N], the samples fitted and those left out; ``law`` is ``None`` with fewer than 10 samples.
        """
        if d is None:
            S = np.array(self.samples) if self.samples else np.zeros((0, 3))
            d, dd, f = S.T if len(S) else (np.zeros(0),) * 3
        d, dd, f = (np.asarray(x, float) for x in (d, dd, f))
        keep = f > self.threshold
        d, dd, f = d[keep], dd[keep], f[keep]
        out = {"law": None, "exponent": None, "meeting": None, "rms": None, "samples": int(len(d)), "trimmed": 0,
               "rms_by_law": {}}
        if len(d) < 10:
            return out
        N = len(d)
        fits = {fam: _fit_family(fam, d, dd, f) for fam in FAMILIES}

        # (a residual below a part in 1e8 of the force is the arithmetic's: families that reach it tie)
        floor = N * (1e-8 * float(np.abs(f).max())) ** 2

        def bic(fam):
            p = len(FAMILIES[fam]) + 1 + (fam in _WITH_EXPONENT)  # the coefficients, d0, n
            return N * math.log(max(fits[fam][0], floor) / N) + p * math.log(N)

        # a family of more parameters than the linear law's is kept only on strong evidence for it
        # (a BIC lower by EVIDENCE): through the encoders' noise a weak preference is the noise's,
        # and a run that presses deeper than the touch extrapolates the family
        fam = min(fits, key=lambda k: bic(k) + (0.0 if k == "linear" else EVIDENCE))
        cost, d0, n, coef = fits[fam]
        # the samples the fit leaves far off (a jolt, a sample read off the face) out, and the law again
        r = columns(fam, d - d0, dd, n) @ coef - f
        sigma = 1.4826 * float(np.median(np.abs(r - np.median(r))))
        far = np.abs(r) > TRIM * max(sigma, 1e-3 * float(np.abs(f).max()))
        if far.any() and (~far).sum() >= 10:
            d, dd, f = d[~far], dd[~far], f[~far]
            cost, d0, n, coef = _fit_family(fam, d, dd, f)
        self.family, self.exponent, self.d0 = fam, n, d0
        X = columns(fam, d - d0, dd, n)
        self.A, self.y = X.T @ X, X.T @ f
        self.n = len(d)
        self.deepest = max(self.deepest, float(d.max()))
        self._set(coef)
        self.samples = []
        out.update(law=fam, exponent=n if fam in _WITH_EXPONENT else None, meeting=d0,
                   rms=float(math.sqrt(cost / len(d))), trimmed=int(far.sum()),
                   rms_by_law={k: float(math.sqrt(v[0] / N)) for k, v in fits.items()})
        return out

    def _set(self, coef) -> None:
        self.coef = np.asarray(coef, float)
        th = np.zeros(_k.MODEL_D0 + 1)
        for at, x in zip(FAMILIES[self.family], self.coef, strict=True):
            th[at] = x
        th[_k.MODEL_N] = self.exponent if self.family in _WITH_EXPONENT else 0.0
        th[_k.MODEL_D0] = self.d0
        self.theta = th

    # -- learning on -----------------------------------------------------------------------------
    def update(self, d: float, dd: float, f: float) -> None:
        """Learn from a sample of the run (see the module docstring); one at or below
        :attr:`threshold`, or out of contact by the reached geometry, teaches nothing.

        Before a fit (a run without the calibration touch) the samples within
        :data:`BOOTSTRAP_NEAR` of the nominal contact are kept, and the law is fitted once
        :data:`BOOTSTRAP` have come.

        Args:
            d: The reached penetration [m].
            dd: Its rate [m/s].
            f: The sensed normal force [N].
        """
        if not f > self.threshold:
            return
        if self.family is None:
            if d > -BOOTSTRAP_NEAR and len(self.samples) < MAX_SAMPLES:
                self.samples.append((float(d), float(dd), float(f)))
                if len(self.samples) >= BOOTSTRAP:
                    self.fit()
            return
        s = d - self.d0
        if not s > 0.0:  # a force the geometry says is no contact: it passes through, unlearnt
            self.rejected += 1
            return
        phi = columns(self.family, s, dd, self.exponent)[0]
        model = float(phi @ self.coef)
        delta = max(HUBER_FORCE, HUBER_SHARE * abs(model))
        r = abs(f - model)
        if r > REJECT * delta:
            self.rejected += 1
            return
        w = 1.0 if r <= delta else delta / r
        self.A += w * np.outer(phi, phi)
        self.y += w * phi * f
        self.n += 1
        self.deepest = max(self.deepest, float(d))
        coef = _solve_normal(self.A, self.y)
        if coef is not None and coef[0] > 0.0:
            self._set(coef)

    def update_friction(self, f: float, f_t: float) -> None:
        """Add a sample of the sensed force in contact to the friction's estimate.

        Coulomb's coefficient is the largest ratio of the tangential to the normal force among the
        samples whose normal force is above :data:`FRICTION_FORCE` and :data:`FRICTION_SHARE` of the
        largest seen: the slip of a contact reaches its friction cone, where sticking stays inside
        it. A ratio below :data:`FRICTION_FLOOR` leaves it 0.

        Args:
            f: The sensed normal force [N].
            f_t: The sensed tangential force's magnitude [N].
        """
        if not f >= FRICTION_FORCE:
            return
        self._f_peak = max(self._f_peak, float(f))
        if f >= FRICTION_SHARE * self._f_peak:
            self._ratio = max(self._ratio, float(f_t) / float(f))
            self.friction = self._ratio if self._ratio >= FRICTION_FLOOR else 0.0

    # -- the model -------------------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        """Whether a law has been fitted."""
        return self.theta is not None

    @property
    def stiffness(self) -> float:
        """The law's leading spring coefficient ``k`` [N/m, or N/m^n]; NaN before a fit."""
        return float(self.coef[0]) if self.ready else float("nan")

    @property
    def damping(self) -> float:
        """The law's damping coefficient ``c`` [N s/m, or N s/m^(n+1)]; NaN before a fit."""
        return float(self.coef[-1]) if self.ready else float("nan")

    @property
    def meeting(self) -> float:
        """``d_0``: the nominal penetration at which the surfaces meet [m]; NaN before a fit."""
        return float(self.d0) if self.ready else float("nan")

    def tangent_stiffness(self, d: float) -> float:
        """The model's ``df/dd`` at a penetration, or at the deepest seen if that is deeper.

        Args:
            d: The penetration [m].

        Returns:
            The spring's slope there [N/m]; NaN before a fit.
        """
        if not self.ready:
            return float("nan")
        th = self.theta
        s = max(max(d, self.deepest) - self.d0, 0.0)
        n = th[_k.MODEL_N]
        slope = th[_k.MODEL_A1] + 3.0 * th[_k.MODEL_A3] * s * s
        if th[_k.MODEL_AN]:
            slope += n * th[_k.MODEL_AN] * s ** (n - 1.0) if s > 0.0 or n >= 1.0 else 0.0
        return float(max(slope, 0.0))

    def force(self, d: float, dd: float) -> float:
        """The model's normal force, unilateral and zero before the surfaces meet.

        Args:
            d: The penetration [m].
            dd: Its rate [m/s].

        Returns:
            The force [N]; 0 before a fit.
        """
        if not self.ready:
            return 0.0
        return _k.model_force(self.model(), float(d) - self.d0, float(dd))

    def model(self, friction: float | None = None, slip: float = FRICTION_SLIP) -> np.ndarray:
        """The law and friction as the compiled contact model takes them (``MODEL_SIZE`` values).

        Args:
            friction: Coulomb's coefficient (default: the estimate's).
            slip: The slip speed below which friction is regularised [m/s].

        Returns:
            ``theta`` followed by the friction and the slip.
        """
        return np.concatenate([self.theta, [self.friction if friction is None else friction, slip]])


__all__ = ["CONTACT_THRESHOLD", "ContactEstimator", "FAMILIES", "columns", "linear_rms"]
