r"""Identification of the mounted hardware's mass properties and the sensor's biases (Sec. III-B).

The sensor reads the payload's reaction, so for every sample (:mod:`rss_pin.zerog.payload`)

.. math:: F_S = -Y(v_S, a_S - g)\,\pi + b, \qquad
          \pi = [m,\ m c,\ I_{xx}, I_{xy}, I_{yy}, I_{xz}, I_{yz}, I_{zz}] ,\quad b = [f_{bias}; \tau_{bias}]

with ``Y`` Pinocchio's body regressor at {S} (``pin.bodyRegressor``; :func:`body_regressor_batch`
is its vectorised twin), ``pi`` about the origin of {S}. Three methods:

* ``sequential`` -- the paper's: Eq. 16 (``f_S = f_bias + m R^T g``: mass and force bias), Eqs.
  17-18 (``tau_S = tau_bias - [m R^T g] r``: centre of mass and torque bias), then Eq. 19 (the
  inertia from the full model with those held).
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

from ..errors import RssPinError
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
        pl = self.payload
        return {"method": self.method, "mass": pl.mass, "com": pl.com.tolist(),
                "inertia": pl.inertia.tolist() if self.inertia_identified else None,
                "force_bias": self.force_bias.tolist(), "torque_bias": self.torque_bias.tolist(),
                "diagnostics": self.diagnostics}


def regressor(R_0P, v_P, a_P, M_PS: pin.SE3, gravity=GRAVITY) -> np.ndarray:
    """The stacked ``(6N, 16)`` matrix ``A`` with ``F_S = A [pi; b]`` (rows: f then tau per sample)."""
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


def _diagnose(A: np.ndarray, y: np.ndarray, x: np.ndarray, fixed: np.ndarray | None = None) -> dict:
    """Rank, condition, parameter std, residual RMS and the unidentifiable parameters."""
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    As = A / norms
    s = np.linalg.svd(As, compute_uv=False)
    tol = s[0] * max(A.shape) * np.finfo(float).eps * 1e3
    rank = int((s > tol).sum())
    r = A @ x - y
    dof = max(1, A.shape[0] - rank)
    sigma2 = float(r @ r) / dof
    AtA = As.T @ As
    cov = sigma2 * np.linalg.pinv(AtA, rcond=1e-12) / np.outer(norms, norms)
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    null = np.zeros(16, bool)
    if rank < 16:
        _, _, Vt = np.linalg.svd(As, full_matrices=False)
        null = (np.abs(Vt[rank:]) > 1e-6).any(axis=0)
    bad = null | (std > 0.05 * _scales(x))
    if fixed is not None:
        bad &= ~fixed
    names = [PARAMETERS[i] for i in np.flatnonzero(bad)]
    res = r.reshape(-1, 6)
    return {
        "samples": int(A.shape[0] // 6), "rank": rank,
        "condition_number": float(s[0] / s[-1]) if s[-1] > 0 else math.inf,
        "std": dict(zip(PARAMETERS, std.tolist(), strict=True)),
        "residual_rms_force": float(np.sqrt((res[:, :3] ** 2).mean())),
        "residual_rms_torque": float(np.sqrt((res[:, 3:] ** 2).mean())),
        "unidentifiable": names,
    }


def _finish(method, x, diag) -> Identification:
    pl = PayloadInertia.from_dynamic_parameters(x[:10], check=False) if x[0] > 0 else None
    diag["physically_consistent"] = pl is not None and consistency_problem(pl.mass, pl.inertia) is None
    if diag["unidentifiable"]:
        warnings.warn(f"{method} identification: the data cannot identify {', '.join(diag['unidentifiable'])}"
                      " (add dynamic excitation: rss_pin.zerog.synthetic.dynamic_program)", IdentifiabilityWarning,
                      stacklevel=3)
    return Identification(method, x[:10].copy(), x[10:13].copy(), x[13:].copy(), diag)


def identify(R_0P, v_P, a_P, F_S, M_PS: pin.SE3, method: str = "joint", gravity=GRAVITY,
             mask=None) -> Identification:
    """Identify ``[pi; biases]`` from ``N`` samples: orientation of {P}, its body twist and
    acceleration (:mod:`rss_pin.zerog.estimation`), and ``F_S`` in {S}. ``mask`` selects samples."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    R_0P, v_P, a_P, F_S = (np.asarray(x, float) for x in (R_0P, v_P, a_P, F_S))
    if mask is not None:
        R_0P, v_P, a_P, F_S = R_0P[mask], v_P[mask], a_P[mask], F_S[mask]
    if len(F_S) < 4:
        raise IdentificationError(f"need at least 4 samples, got {len(F_S)}")
    A = regressor(R_0P, v_P, a_P, M_PS, gravity)
    y = F_S.reshape(-1)
    if method == "joint":
        x = np.linalg.lstsq(A, y, rcond=None)[0]
        return _finish(method, x, _diagnose(A, y, x))
    if method == "sequential":
        return _sequential(A, y, R_0P, F_S, M_PS, gravity)
    return _consistent(A, y)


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
        raise IdentificationError(f"Eq. 16 gives a mass of {m:.4g} kg: no payload, or the log's gravity is wrong")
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
    pi0 = x_ls[:10].copy()
    pl = PayloadInertia.from_dynamic_parameters(pi0, check=False) if pi0[0] > 0 else None
    if pl is None or consistency_problem(pl.mass, pl.inertia):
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
    diag = _diagnose(A, y, x)
    diag["optimizer"] = {"iterations": int(sol.nfev), "status": int(sol.status)}
    return _finish("consistent", x, diag)


def identify_log(log, sensor_placement: pin.SE3, method: str = "joint", force_limit: float | None = None,
                 torque_limit: float | None = None, window: float = 0.3) -> Identification:
    """From a :class:`~rss_pin.zerog.synthetic.SensorLog`: offline (zero-lag) motion estimates, samples
    at the sensor's range left out (and counted), then :func:`identify`."""
    from ..io import saturated_samples
    from .estimation import offline

    v, a = offline(log.t, log.position, log.quaternion, window=window)
    mask = np.ones(len(log.t), bool)
    if force_limit is not None or torque_limit is not None:
        mask = ~saturated_samples(log.wrench, force_limit or math.inf, torque_limit or math.inf)
    res = identify(log.rotations, v, a, log.wrench, sensor_placement, method, mask=mask)
    res.diagnostics["saturated_samples"] = int((~mask).sum())
    return res
