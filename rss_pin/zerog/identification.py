r"""Identification of the mounted hardware's mass properties and the sensor's biases (Sec. III-B).

The sensor reads the payload's reaction, so for every sample (:mod:`rss_pin.zerog.payload`)

.. math:: F_S = -Y(v_S, a_S - g)\,\pi + b, \qquad
          \pi = [m,\ m c,\ I_{xx}, I_{xy}, I_{yy}, I_{xz}, I_{yz}, I_{zz}] ,\quad b = [f_{bias}; \tau_{bias}]

with ``Y`` Pinocchio's body regressor at {S} (``pin.bodyRegressor``; :func:`body_regressor_batch`
is its vectorised twin), ``pi`` about the origin of {S}. Three methods:

* ``sequential`` -- the paper's: Eq. 16 (the static reading of Eq. 15, ``f_S = f_bias + m R^T g``,
  for the mass and the force bias), Eqs. 17-18 (``tau_S = tau_bias - [m R^T g] r``: centre of
  mass and torque bias), then Eq. 19 (the inertia from the full model with those held).
* ``joint`` -- one least squares of all 16 unknowns over every sample.
* ``consistent`` -- the same fit over physically consistent bodies only: ``pi`` from log-Cholesky
  parameters (``pin.LogCholeskyParameters``, with its Jacobian), so the mass is positive and the
  inertia positive definite and within the triangle inequalities, by construction.

Diagnostics: the regressor's rank and condition number (columns scaled to unit norm), a standard
deviation per parameter (``sigma^2 (A^T A)^-1``), the residual RMS, and ``unidentifiable``: the
parameters the data cannot pin down -- in the numerical null space, or with a standard deviation
above 5 % of their group's scale. Static poses leave every inertia parameter unidentifiable; an
:class:`IdentifiabilityWarning` then names them, and they are reported as not identified rather
than as numbers.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import ChoiceError, RssPinError
from ..spatial import as_finite
from .payload import GRAVITY, PayloadInertia, body_regressor_batch, consistency_problem, sensor_motion

PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
              "fbx", "fby", "fbz", "tbx", "tby", "tbz")
METHODS = ("joint", "sequential", "consistent")


class IdentifiabilityWarning(UserWarning):
    """The data cannot identify some parameters (named in the message)."""


class IdentificationError(RssPinError, ValueError):
    """Identification could not be carried out (too few samples, no mass)."""


@dataclass
class Identification:
    """Result: the payload (``None`` if its mass cannot be found), biases, and diagnostics."""

    method: str
    pi: np.ndarray  # 10 dynamic parameters about the origin of {S}
    force_bias: np.ndarray
    torque_bias: np.ndarray
    diagnostics: dict = field(default_factory=dict)

    @property
    def payload(self) -> PayloadInertia:
        """The mass properties (unchecked: see ``diagnostics["physically_consistent"]``)."""
        return PayloadInertia.from_dynamic_parameters(self.pi, check=False)

    @property
    def inertia_identified(self) -> bool:
        return not any(p.startswith("I") for p in self.diagnostics.get("unidentifiable", []))

    def to_dict(self) -> dict:
        """The fit as JSON-ready numbers, as ``rss-pin identify`` writes it.

        Returns:
            ``{"method", "mass", "com", "inertia", "force_bias", "torque_bias", "diagnostics"}``;
            ``inertia`` is ``None`` when it was not identified.
        """
        pl = self.payload
        return {"method": self.method, "mass": pl.mass, "com": pl.com.tolist(),
                "inertia": pl.inertia.tolist() if self.inertia_identified else None,
                "force_bias": self.force_bias.tolist(), "torque_bias": self.torque_bias.tolist(),
                "diagnostics": self.diagnostics}


def regressor(R_0P, v_P, a_P, M_PS: pin.SE3, gravity=GRAVITY) -> np.ndarray:
    """The stacked regressor of the payload's parameters and the sensor's biases.

    Args:
        R_0P: ``(N, 3, 3)`` orientations of {P} in {0}.
        v_P: ``(N, 6)`` body twists of {P}.
        a_P: ``(N, 6)`` body accelerations of {P}.
        M_PS: The sensor's placement in {P}.
        gravity: Gravity in {0} [m/s^2].

    Returns:
        The ``(6N, 16)`` matrix ``A`` with ``F_S = A [pi; b]`` (rows: f then tau, per sample).
    """
    v_S, a_S = sensor_motion(M_PS, R_0P, v_P, a_P, gravity)
    Y = body_regressor_batch(v_S, a_S)
    n = len(Y)
    A = np.zeros((n, 6, 16))
    A[:, :, :10] = -Y
    A[:, :, 10:] = np.eye(6)
    return A.reshape(6 * n, 16)


def _scales(x: np.ndarray) -> np.ndarray:
    """Per-parameter scale for the identifiability test: the mass, its moment, its inertia, 10 N / 1 N m."""
    m = max(abs(x[0]), 1e-9)
    s = np.empty(16)
    s[0] = m
    s[1:4] = max(np.abs(x[1:4]).max(), 0.01 * m)
    s[4:10] = max(np.abs(x[4:10]).max(), 1e-3 * m)
    s[10:13] = 10.0
    s[13:16] = 1.0
    return s


NOISE_FLOOR = 0.01  # N (N m): the least noise assumed, below any six-axis sensor's resolution
# a full-rank fit whose force residual passes the sensor's force noise by this factor is not the
# data's model: a wrong sensor frame or units, not too little excitation
MISMATCH = 5.0


def sensor_noise(y: np.ndarray) -> tuple[float, float]:
    """The sensor's noise (RMS force [N], torque [N m]) from its readings alone.

    The second differences of successive samples cancel any reading that changes linearly over
    three samples, and leave ``6 sigma^2`` of white noise.

    Args:
        y: ``(6N,)`` readings ``[f; tau]``, sample after sample.

    Returns:
        ``(force, torque)``, each at least :data:`NOISE_FLOOR`.
    """
    w = y.reshape(-1, 6)
    if len(w) < 3:
        return NOISE_FLOOR, NOISE_FLOOR
    dd = w[2:] - 2.0 * w[1:-1] + w[:-2]
    return (max(float(np.sqrt((dd[:, :3] ** 2).mean() / 6.0)), NOISE_FLOOR),
            max(float(np.sqrt((dd[:, 3:] ** 2).mean() / 6.0)), NOISE_FLOOR))


def _scaled_svd(A: np.ndarray):
    """``(norms, s, Vt, rank)`` of ``A`` with its columns scaled to unit norm: what the diagnostics
    need of the regressor alone, whatever the fit (computed once when a method diagnoses two fits)."""
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    # a tall A's singular values and right vectors are its QR factor R's (16 x 16), as accurately,
    # without the (6N, 16) left vectors that no diagnostic reads
    _, s, Vt = np.linalg.svd(np.linalg.qr(A / norms, mode="r"))
    tol = s[0] * max(A.shape) * np.finfo(float).eps * 1e3
    return norms, s, Vt, int((s > tol).sum())


def _diagnose(A: np.ndarray, y: np.ndarray, x: np.ndarray, fixed: np.ndarray | None = None, svd=None) -> dict:
    """Rank, condition, parameter std, residual RMS and the unidentifiable parameters (``svd``:
    :func:`_scaled_svd` of ``A``, if already computed).

    The standard deviations come from the scaled regressor's SVD, every direction above the rank
    tolerance kept (a pseudo-inverse with a looser cut would drop weak directions and understate
    them), with the residual's noise but at least :data:`NOISE_FLOOR`: noise-free data cannot claim
    to identify what only its round-off distinguishes (one orientation, a motion of 1e-7 m/s^2).
    """
    norms, s, Vt, rank = _scaled_svd(A) if svd is None else svd
    r = A @ x - y
    dof = max(1, A.shape[0] - rank)
    sigma2 = max(float(r @ r) / dof, NOISE_FLOOR**2)
    V = Vt[:rank].T
    std = np.sqrt(sigma2 * ((V / s[:rank]) ** 2).sum(axis=1)) / norms
    null = np.zeros(16, bool)
    if rank < 16:
        null = (np.abs(Vt[rank:]) > 1e-6).any(axis=0)
    bad = null | (std > 0.05 * _scales(x))
    # what the data lack whatever the fit: the same test at the sensor's own noise, not the residual's
    nf, nt = sensor_noise(y)
    lack = null | (std * math.sqrt((0.5 * (nf * nf + nt * nt)) / sigma2) > 0.05 * _scales(x))
    if fixed is not None:
        bad &= ~fixed
        lack &= ~fixed
    names = [PARAMETERS[i] for i in np.flatnonzero(bad)]
    res = r.reshape(-1, 6)
    rf, rt = float(np.sqrt((res[:, :3] ** 2).mean())), float(np.sqrt((res[:, 3:] ** 2).mean()))
    return {
        "samples": int(A.shape[0] // 6), "rank": rank,
        "condition_number": float(s[0] / s[-1]) if s[-1] > 0 else math.inf,
        "std": dict(zip(PARAMETERS, std.tolist(), strict=True)),
        "residual_rms_force": rf, "residual_rms_torque": rt,
        "noise_rms_force": nf, "noise_rms_torque": nt,
        # (the forces: the torques' residual also holds the motion estimate's error times the lever)
        "model_mismatch": bool(rank == 16 and rf > MISMATCH * nf),
        "unidentifiable": names,
        "lacking_excitation": [PARAMETERS[i] for i in np.flatnonzero(lack)],
    }


_FRAME_FIRST = ("Check first the sensor's frame in {P} (--sensor-rpy, in degrees; --sensor-xyz, in m) and the "
                "log's units (N, N m, m, a unit quaternion w first)")
_WRONG_SIGN = ("forces of the wrong sign (the sensor reads the payload's weight: f_z is about -m g with the "
               "sensor upright), no payload, or the log's gravity is wrong")


def _check_mass(method, x, diag, start: bool = False) -> None:
    """:class:`IdentificationError` when the data cannot give a mass: a fit whose mass is not
    positive, or a log that cannot tell the mass apart (one orientation, too few samples)."""
    std_m = diag["std"]["m"]
    lead = f"{method} identification" + (": the unconstrained fit it starts from" if start else "")
    weak = "m" in diag["unidentifiable"]
    if weak and diag["rank"] < 16:
        raise IdentificationError(
            f"{lead} cannot identify the mass (estimate {x[0]:.4g} kg): the regressor has rank {diag['rank']} of 16 "
            f"over {diag['samples']} samples, and the mass is in its null space: the payload needs several "
            "orientations -- at least two gravity directions")
    if not x[0] > 0:
        raise IdentificationError(f"{lead} gives a mass of {x[0]:.4g} kg (std {std_m:.3g} kg): " + _WRONG_SIGN)
    if weak and diag["model_mismatch"]:
        raise IdentificationError(
            f"{lead} cannot identify the mass (estimate {x[0]:.4g} kg, std {std_m:.3g} kg): the fit leaves "
            f"{diag['residual_rms_force']:.3g} N RMS where the sensor's noise explains "
            f"{diag['noise_rms_force']:.3g} N, so no rigid body on this sensor fits the log. " + _FRAME_FIRST)
    if weak:
        raise IdentificationError(
            f"{lead} cannot identify the mass (estimate {x[0]:.4g} kg): its std {std_m:.3g} kg is over 5 % of it "
            f"over {diag['samples']} samples: a longer log, or more orientations and accelerations "
            "(rss_pin.zerog.synthetic.dynamic_program)")


def _finish(method, x, diag) -> Identification:
    _check_mass(method, x, diag)
    pl = PayloadInertia.from_dynamic_parameters(x[:10], check=False)
    diag["physically_consistent"] = consistency_problem(pl.mass, pl.inertia) is None
    if diag["model_mismatch"]:
        warnings.warn(
            f"{method} identification: the fit leaves {diag['residual_rms_force']:.3g} N and "
            f"{diag['residual_rms_torque']:.3g} N m RMS where the sensor's noise explains "
            f"{diag['noise_rms_force']:.3g} N and {diag['noise_rms_torque']:.3g} N m: no rigid body on this sensor "
            "fits the log. " + _FRAME_FIRST, IdentifiabilityWarning, stacklevel=3)
    if diag["lacking_excitation"]:
        warnings.warn(f"{method} identification: the data cannot identify {', '.join(diag['lacking_excitation'])}"
                      " (add dynamic excitation: rss_pin.zerog.synthetic.dynamic_program)", IdentifiabilityWarning,
                      stacklevel=3)
    elif diag["unidentifiable"]:
        warnings.warn(f"{method} identification: {', '.join(diag['unidentifiable'])} not identified to 5 % at "
                      "this residual; the motion would identify them were the residual the sensor's noise",
                      IdentifiabilityWarning, stacklevel=3)
    return Identification(method, x[:10].copy(), x[10:13].copy(), x[13:].copy(), diag)


def identify(R_0P, v_P, a_P, F_S, M_PS: pin.SE3, method: str = "joint", gravity=GRAVITY,
             mask=None, reject: float | None = None) -> Identification:
    """Identify the payload's inertial parameters and the sensor's biases from samples.

    ``reject`` leaves out the samples that no one rigid body explains -- a residual of the joint fit
    beyond ``reject`` robust standard deviations in any axis (:func:`inliers`) -- before the method's
    fit: a motion the estimates cannot resolve (a drive catching up on a late setpoint jolts the
    hardware for a few milliseconds; a smoothing window of 0.3 s sees none of it), a knock, a corrupt
    sample. ``diagnostics["rejected"]`` counts them.

    Args:
        R_0P: ``(N, 3, 3)`` orientations of {P} in {0}.
        v_P: ``(N, 6)`` body twists of {P} (:mod:`rss_pin.zerog.estimation`).
        a_P: ``(N, 6)`` body accelerations of {P}.
        F_S: ``(N, 6)`` sensor readings ``[f; tau]`` in {S} [N, N m].
        M_PS: The sensor's placement in {P}.
        method: ``"sequential"``, ``"joint"`` or ``"consistent"`` (physically consistent).
        gravity: Gravity in {0} [m/s^2].
        mask: ``(N,)`` booleans selecting the samples (``None``: all).
        reject: Standard deviations beyond which a sample is left out (at least 2; ``None``: none).

    Returns:
        The fit of ``[pi; biases]``, with the payload and its diagnostics (rank, residuals, advice).

    Raises:
        ChoiceError: ``method`` is unknown.
        IdentificationError: The samples cannot give a mass (forces of the wrong sign, one
            orientation), or ``reject`` is below 2.
        NonFiniteInputError: An input is not finite.
    """
    if method not in METHODS:
        raise ChoiceError("identification method", method, METHODS)
    if reject is not None and not (isinstance(reject, int | float) and not isinstance(reject, bool)
                                   and 2.0 <= reject < math.inf):
        raise IdentificationError(f"reject must be a number of standard deviations of at least 2, got {reject!r}")
    F_S = as_finite(F_S, "F_S", (-1, 6))
    n = len(F_S)
    R_0P = as_finite(R_0P, "R_0P", (n, 3, 3))
    v_P, a_P = as_finite(v_P, "v_P", (n, 6)), as_finite(a_P, "a_P", (n, 6))
    gravity = as_finite(gravity, "gravity", (3,))
    M_PS = pin.SE3(as_finite(M_PS.rotation, "sensor placement rotation", (3, 3)),
                   as_finite(M_PS.translation, "sensor placement translation", (3,)))
    if mask is not None:
        mask = _as_mask(mask, n)
        R_0P, v_P, a_P, F_S = R_0P[mask], v_P[mask], a_P[mask], F_S[mask]
    if len(F_S) < 4:
        raise IdentificationError(f"need at least 4 samples, got {len(F_S)}")
    _refuse_outliers(F_S, mask)
    A = regressor(R_0P, v_P, a_P, M_PS, gravity)
    y = F_S.reshape(-1)
    if not np.isfinite(A).all():
        k = int(np.flatnonzero(~np.isfinite(A).all(axis=1))[0]) // 6
        raise IdentificationError(f"sample {_original(k, mask)}: the motion is too large to form the regressor "
                                  f"(|v| {np.abs(v_P[k]).max():.3g}, |a| {np.abs(a_P[k]).max():.3g}): a corrupt pose?")
    rejected = 0
    if reject is not None:
        keep = inliers(A, y, reject)
        rejected = int((~keep).sum())
        if keep.sum() < max(4, MIN_INLIERS * len(keep)):
            raise IdentificationError(
                f"{rejected} of {len(keep)} samples disagree with any one rigid body by over {reject:g} robust "
                "standard deviations: the hardware in contact, or a log whose poses and wrenches are not of the "
                "same times?")
        if rejected:
            rows = np.repeat(keep, 6)
            A, y, R_0P, F_S = A[rows], y[rows], R_0P[keep], F_S[keep]
    if method == "joint":
        x = np.linalg.lstsq(A, y, rcond=None)[0]
        res = _finish(method, x, _diagnose(A, y, x))
    elif method == "sequential":
        res = _sequential(A, y, R_0P, F_S, M_PS, gravity)
    else:
        res = _consistent(A, y)
    res.diagnostics["rejected"] = rejected
    return res


MIN_INLIERS = 0.2  # of the samples, that must agree with one rigid body (reject): else the log is refused
SPREAD_QUANTILE = 0.25  # of the residuals' distances from their median that measures their spread
_SPREAD_NORMAL = 0.31863936396437514  # that quantile of |z| for z ~ N(0, 1) (scipy.stats.norm.ppf(0.625))


def inliers(A: np.ndarray, y: np.ndarray, k: float, rounds: int = 50) -> np.ndarray:
    """The samples that one rigid body explains, found by refitting on the samples kept.

    Each round fits the samples kept and measures each axis's spread of the residuals: the quarter
    of them nearest their median, scaled to a normal spread's standard deviation, and at least
    :data:`NOISE_FLOOR` (so exact data keeps every sample). It keeps the samples within ``k`` of it,
    until the kept set stands.

    A single gross sample moves a least-squares fit; a quantile moves by at most one sample. The
    median absolute deviation (Huber, *Robust Statistics*, 1981) stands until half the samples are
    gross; this spread stands until three quarters are, which a drive that jolts after every stall
    of its loop can reach. Beyond that no spread tells noise from the outliers: a residual RMS
    (``diagnostics``) far above the sensor's noise then says so.

    Args:
        A: The stacked regressor, six rows a sample.
        y: The stacked readings.
        k: The robust standard deviations a residual may reach.
        rounds: The most refits.

    Returns:
        ``(N,)`` booleans, the samples kept.
    """
    n = len(y) // 6
    keep = np.ones(n, bool)
    for _ in range(rounds):
        rows = np.repeat(keep, 6)
        x = np.linalg.lstsq(A[rows], y[rows], rcond=None)[0]
        r = (y - A @ x).reshape(n, 6)
        centre = np.median(r[keep], axis=0)
        spread = np.quantile(np.abs(r[keep] - centre), SPREAD_QUANTILE, axis=0) / _SPREAD_NORMAL
        new = (np.abs(r - centre) <= k * np.maximum(spread, NOISE_FLOOR)).all(axis=1)
        if (new == keep).all() or new.sum() < 4:
            return new
        keep = new
    return keep


OUTLIER_RATIO = 1e3  # a wrench this many times the log's median (and 1 N / 1 N m) is a corrupt sample


def _as_mask(mask, n: int) -> np.ndarray:
    """``mask`` as ``n`` booleans, or :class:`IdentificationError` naming its shape and type."""
    mask = np.asarray(mask)
    if mask.shape != (n,) or mask.dtype != bool:
        raise IdentificationError(f"mask must be {n} booleans, got shape {mask.shape} of {mask.dtype}")
    return mask


def _original(k: int, mask) -> int:
    """The index in the caller's arrays of the ``k``-th selected sample."""
    return k if mask is None else int(np.flatnonzero(mask)[k])


def _refuse_outliers(F_S: np.ndarray, mask) -> None:
    for part, unit, first in (("force", "N", 0), ("torque", "N m", 3)):
        mag = np.abs(F_S[:, first:first + 3]).max(axis=1)  # (a norm could overflow)
        limit = OUTLIER_RATIO * max(float(np.median(mag)), 1.0)
        big = np.flatnonzero(mag > limit)
        if big.size:
            k = int(big[0])
            c = int(np.argmax(np.abs(F_S[k, first:first + 3])))
            raise IdentificationError(
                f"sample {_original(k, mask)}: {'ft'[first // 3]}{'xyz'[c]} = {F_S[k, first + c]:.4g} {unit}, over "
                f"{OUTLIER_RATIO:g}x the log's median {part} ({limit / OUTLIER_RATIO:.4g} {unit}): a corrupt sample "
                "(give the sensor's range as force_limit/torque_limit to leave such samples out)")


def _sequential(A, y, R_0P, F_S, M_PS, gravity) -> Identification:
    n = len(F_S)
    g_S = np.einsum("nji,j->ni", R_0P @ M_PS.rotation, np.asarray(gravity, float))  # R^T g per sample
    # Eq. 16: f_S = f_bias + m R^T g
    A16 = np.zeros((n, 3, 4))
    A16[:, :, :3] = np.eye(3)
    A16[:, :, 3] = g_S
    sol16 = np.linalg.lstsq(A16.reshape(-1, 4), F_S[:, :3].reshape(-1), rcond=None)[0]
    fb, m = sol16[:3], sol16[3]
    if not m > 0:
        raise IdentificationError(f"Eq. 16 gives a mass of {m:.4g} kg: " + _WRONG_SIGN)
    # Eqs. 17-18: tau_S = tau_bias + r x (m R^T g) = tau_bias - [m R^T g] r
    w = m * g_S
    A18 = np.zeros((n, 3, 6))
    A18[:, :, :3] = np.eye(3)
    A18[:, 0, 4], A18[:, 0, 5] = w[:, 2], -w[:, 1]
    A18[:, 1, 3], A18[:, 1, 5] = -w[:, 2], w[:, 0]
    A18[:, 2, 3], A18[:, 2, 4] = w[:, 1], -w[:, 0]
    sol18 = np.linalg.lstsq(A18.reshape(-1, 6), F_S[:, 3:].reshape(-1), rcond=None)[0]
    tb, r = sol18[:3], sol18[3:]
    # Eq. 19: the inertia from the full model, mass, centre of mass and biases held
    x = np.zeros(16)
    x[0], x[1:4], x[10:13], x[13:16] = m, m * r, fb, tb
    known = np.r_[0:4, 10:16]
    rhs = y - A[:, known] @ x[known]
    x[4:10] = np.linalg.lstsq(A[:, 4:10], rhs, rcond=None)[0]
    diag = _diagnose(A, y, x)
    diag["steps"] = {"eq16": {"mass": float(m), "force_bias": fb.tolist()},
                     "eq18": {"com": r.tolist(), "torque_bias": tb.tolist()}}
    return _finish("sequential", x, diag)


def _logchol_fit(pi_target: np.ndarray) -> np.ndarray:
    """Log-Cholesky parameters whose body is closest to ``pi_target`` (a starting point)."""
    from scipy.optimize import least_squares

    m = max(pi_target[0], 1e-3)
    theta0 = np.zeros(10)
    theta0[0] = 0.5 * math.log(m)
    res = least_squares(lambda th: pin.LogCholeskyParameters(th).toDynamicParameters() - pi_target, theta0,
                        jac=lambda th: pin.LogCholeskyParameters(th).calculateJacobian(), method="lm")
    return res.x


def _consistent(A, y) -> Identification:
    from scipy.optimize import least_squares

    # |A x - y|^2 = |U x - d|^2 + const with A^T A = U^T U: 16 residuals instead of 6N
    AtA, Aty = A.T @ A, A.T @ y
    U = np.linalg.cholesky(AtA + 1e-12 * np.trace(AtA) / 16 * np.eye(16)).T
    d = np.linalg.solve(U.T, Aty)
    x_ls = np.linalg.lstsq(A, y, rcond=None)[0]
    # the unconstrained fit must find a body: else the consistent one only finds the boundary (0 kg)
    svd = _scaled_svd(A)
    _check_mass("consistent", x_ls, _diagnose(A, y, x_ls, svd=svd), start=True)
    pi0 = x_ls[:10].copy()
    pl = PayloadInertia.from_dynamic_parameters(pi0, check=False)  # (its mass is positive: checked above)
    if consistency_problem(pl.mass, pl.inertia):
        m = max(pi0[0], 1.0)
        c = pi0[1:4] / m
        pi0 = PayloadInertia(m, c, np.eye(3) * m * 0.05).dynamic_parameters()  # a small, plausible body
    theta0 = _logchol_fit(pi0)

    def fun(z):
        x = np.concatenate([pin.LogCholeskyParameters(z[:10]).toDynamicParameters(), z[10:]])
        return U @ x - d

    def jac(z):
        J = np.zeros((16, 16))
        J[:10, :10] = pin.LogCholeskyParameters(z[:10]).calculateJacobian()
        J[10:, 10:] = np.eye(6)
        return U @ J

    z0 = np.concatenate([theta0, x_ls[10:]])
    sol = least_squares(fun, z0, jac=jac, method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    x = np.concatenate([pin.LogCholeskyParameters(sol.x[:10]).toDynamicParameters(), sol.x[10:]])
    diag = _diagnose(A, y, x, svd=svd)
    diag["optimizer"] = {"iterations": int(sol.nfev), "status": int(sol.status)}
    return _finish("consistent", x, diag)


MAX_SPEED = 10.0  # m/s: no RSS axis moves its payload this fast; a log that does holds a corrupt pose


def identify_log(log, sensor_placement: pin.SE3, method: str = "joint", force_limit: float | None = None,
                 torque_limit: float | None = None, window: float = 0.3,
                 max_speed: float = MAX_SPEED, mask=None, reject: float | None = None) -> Identification:
    """Identify the payload and the biases from a sensor log.

    The motion is estimated offline (zero lag); samples at the sensor's range are left out and
    counted; then :func:`identify` fits the samples ``mask`` selects, its outliers beyond ``reject``
    robust standard deviations left out.

    Args:
        log: A :class:`~rss_pin.zerog.synthetic.SensorLog` (times, positions, quaternions, wrenches).
        sensor_placement: The sensor's placement in {P}.
        method: ``"sequential"``, ``"joint"`` or ``"consistent"``.
        force_limit: The sensor's force range [N]; samples at it are left out (``None``: none).
        torque_limit: The sensor's torque range [N m].
        window: The smoothing window of the motion estimates [s].
        max_speed: The fastest a position may move between samples [m/s].
        mask: Booleans selecting the samples (``None``: all).
        reject: Standard deviations beyond which a sample is left out (``None``: none).

    Returns:
        The fit (:func:`identify`'s).

    Raises:
        IdentificationError: A position jumps faster than ``max_speed`` (the samples named), or the
            log cannot give a mass.
        ChoiceError: ``method`` is unknown.
    """
    from ..io import saturated_samples
    from .estimation import offline

    with np.errstate(over="ignore", invalid="ignore"):  # a corrupt pose overflows: it is named below
        speed = np.abs(np.diff(log.position, axis=0)).max(axis=1) / np.diff(log.t)
    fast = np.flatnonzero(~(speed <= max_speed))
    if fast.size:
        k = int(fast[0])
        raise IdentificationError(
            f"samples {k} and {k + 1} (t = {log.t[k]:g} s): the position moves {speed[k]:.3g} m/s along an axis, "
            f"over the {max_speed:g} m/s no platform reaches: a corrupt pose?")
    v, a = offline(log.t, log.position, log.quaternion, window=window)
    chosen = np.ones(len(log.t), bool) if mask is None else _as_mask(mask, len(log.t))
    unsaturated = np.ones(len(log.t), bool)
    if force_limit is not None or torque_limit is not None:
        unsaturated = ~saturated_samples(log.wrench, force_limit or math.inf, torque_limit or math.inf)
    res = identify(log.rotations, v, a, log.wrench, sensor_placement, method, mask=chosen & unsaturated,
                   reject=reject)
    res.diagnostics["saturated_samples"] = int((chosen & ~unsaturated).sum())
    return res
