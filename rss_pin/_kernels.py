"""Compiled (numba) kernels for the per-tick hot paths: IK, inverse Jacobian, FK Newton, the
exact workspace intervals, the control tick's context, exact step and QP fill, and the simulator
loop's (the emulated lab's platforms, sensors and contact; the loop's reading, the bodies' steps).

Why numba: each of these is a few hundred flops on 6x3 arrays. In NumPy the per-call overhead
of ~25 small array operations (~1 us each) dominates; compiled, a call takes ~1-3 us, which is
what a 1 kHz control tick with a QP inside can afford. The loop's kernels update flat state
arrays in place (their layouts: ``U_*``, ``C_*``, ``K_*``): each array a kernel returns costs a
microsecond's boxing, and small products are loops (``@`` goes to BLAS, whose call costs more).
``cache=True`` stores the machine code beside this file, so only the first run on a machine
compiles. The public, documented functions live in :mod:`rss_pin.platform.kinematics` and
:mod:`rss_pin.platform.workspace`; this module holds plain-array kernels only. Status codes: 0 ok,
1 pose infeasible, 2 singular, 3 not converged.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_INF = np.inf


# small dense products as loops: numba sends ``@`` to BLAS, whose call costs more than a 3x3 product
# (a transposed argument is a strided view: ``mv(A.T, x)`` is ``A^T x``)
@njit(cache=True, inline="always")
def mv(A, x):
    """``A @ x``."""
    n, m = A.shape
    y = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(m):
            acc += A[i, j] * x[j]
        y[i] = acc
    return y


@njit(cache=True, inline="always")
def mm(A, B):
    """``A @ B``."""
    n, k = A.shape
    m = B.shape[1]
    C = np.zeros((n, m))
    for i in range(n):
        for q in range(k):
            a = A[i, q]
            for j in range(m):
                C[i, j] += a * B[q, j]
    return C


@njit(cache=True, inline="always")
def cross3(a, b):
    y = np.empty(3)
    y[0] = a[1] * b[2] - a[2] * b[1]
    y[1] = a[2] * b[0] - a[0] * b[2]
    y[2] = a[0] * b[1] - a[1] * b[0]
    return y


@njit(cache=True)
def leg_vectors(p, R, base, top):
    d = np.empty((6, 3))
    for i in range(6):
        for r in range(3):
            rb = R[r, 0] * top[i, 0] + R[r, 1] * top[i, 1] + R[r, 2] * top[i, 2]
            d[i, r] = p[r] + rb - base[i, r]
    return d


@njit(cache=True)
def lengths(p, R, base, top):
    d = leg_vectors(p, R, base, top)
    out = np.empty(6)
    for i in range(6):
        out[i] = math.sqrt(d[i, 0] ** 2 + d[i, 1] ** 2 + d[i, 2] ** 2)
    return out


@njit(cache=True)
def plate_yaw(R, neutral_R):
    """The rpy yaw of {P} from neutral: atan2 of ``R R0^T``."""
    Rr = mm(R, neutral_R.T)
    return math.atan2(Rr[1, 0], Rr[0, 0])


@njit(cache=True)
def worst_violation(p, R, base, top, nu, ns, lmin, lmax, cone_u, cone_s, yaw_limit, neutral_R):
    """(excess, kind, leg, value) of the worst limit: kind 0 min length, 1 max, 2/3 cones, 4 the
    plate's yaw (leg -1)."""
    d = leg_vectors(p, R, base, top)
    yaw = plate_yaw(R, neutral_R)
    best, kind, leg, value = abs(yaw) - yaw_limit, 4, -1, yaw
    for i in range(6):
        li = math.sqrt(d[i, 0] ** 2 + d[i, 1] ** 2 + d[i, 2] ** 2)
        cu = (d[i, 0] * nu[i, 0] + d[i, 1] * nu[i, 1] + d[i, 2] * nu[i, 2]) / li
        # spherical: (R^T d) . ns
        cs = 0.0
        for r in range(3):
            cs += d[i, r] * (R[r, 0] * ns[i, 0] + R[r, 1] * ns[i, 1] + R[r, 2] * ns[i, 2])
        cs /= li
        au = math.acos(max(-1.0, min(1.0, cu)))
        as_ = math.acos(max(-1.0, min(1.0, cs)))
        for k, ex, val in ((0, lmin[i] - li, li), (1, li - lmax[i], li),
                           (2, au - cone_u, au), (3, as_ - cone_s, as_)):
            if ex > best:
                best, kind, leg, value = ex, k, i, val
    return best, kind, leg, value


@njit(cache=True)
def inverse_jacobian(p, R, base, top):
    """Rows [n_i; (R b_i) x n_i]; also returns the lengths."""
    J = np.empty((6, 6))
    L = np.empty(6)
    for i in range(6):
        rb0 = R[0, 0] * top[i, 0] + R[0, 1] * top[i, 1] + R[0, 2] * top[i, 2]
        rb1 = R[1, 0] * top[i, 0] + R[1, 1] * top[i, 1] + R[1, 2] * top[i, 2]
        rb2 = R[2, 0] * top[i, 0] + R[2, 1] * top[i, 1] + R[2, 2] * top[i, 2]
        d0, d1, d2 = p[0] + rb0 - base[i, 0], p[1] + rb1 - base[i, 1], p[2] + rb2 - base[i, 2]
        li = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        n0, n1, n2 = d0 / li, d1 / li, d2 / li
        L[i] = li
        J[i, 0], J[i, 1], J[i, 2] = n0, n1, n2
        J[i, 3] = rb1 * n2 - rb2 * n1
        J[i, 4] = rb2 * n0 - rb0 * n2
        J[i, 5] = rb0 * n1 - rb1 * n0
    return J, L


@njit(cache=True)
def exp_so3_left(w, R):
    """exp([w]) @ R by Rodrigues' formula (:func:`_exp_so3_left_into`, into a new array)."""
    out = np.empty((3, 3))
    _exp_so3_left_into(w[0], w[1], w[2], R, np.empty((3, 3)), out)
    return out


@njit(cache=True)
def solve6(J, r):
    """``J x = r`` for a 6x6 ``J`` by Gaussian elimination with partial pivoting, and ``det J``
    (LAPACK's call costs more than its arithmetic at this size). ``x`` is meaningless when the
    determinant is zero."""
    A = J.copy()
    x = r.copy()
    det = 1.0
    for c in range(6):
        piv = c
        big = abs(A[c, c])
        for i in range(c + 1, 6):
            if abs(A[i, c]) > big:
                big, piv = abs(A[i, c]), i
        if piv != c:
            det = -det
            for k in range(6):
                A[c, k], A[piv, k] = A[piv, k], A[c, k]
            x[c], x[piv] = x[piv], x[c]
        d = A[c, c]
        det *= d
        if d == 0.0:
            return x, 0.0
        for i in range(c + 1, 6):
            f = A[i, c] / d
            if f != 0.0:
                for k in range(c + 1, 6):
                    A[i, k] -= f * A[c, k]
                x[i] -= f * x[c]
    for c in range(5, -1, -1):
        acc = x[c]
        for k in range(c + 1, 6):
            acc -= A[c, k] * x[k]
        x[c] = acc / A[c, c]
    return x, det


@njit(cache=True)
def fk_newton(target, p, R, base, top, tol, max_iter):
    """Newton on l(p, R) = target. Returns (p, R, iterations, residual, status)."""
    err = _INF
    for it in range(max_iter + 1):
        J, L = inverse_jacobian(p, R, base, top)
        r = target - L
        err = np.max(np.abs(r))
        if err < tol:
            return p, R, it, err, 0
        if it == max_iter or not math.isfinite(err):
            break
        delta, det = solve6(J, r)
        if abs(det) < 1e-12:
            return p, R, it, err, 2
        p = p + delta[:3]
        R = exp_so3_left(delta[3:], R)
    return p, R, max_iter, err, 3


@njit(cache=True)
def _bound(r, slope, k, lo, klo, hi, khi):
    """Fold root r of constraint k into the running bounds (root at 0 decided by the slope)."""
    if not math.isfinite(r):
        return lo, klo, hi, khi
    if r > 0.0 or (r == 0.0 and slope < 0.0):
        if r < hi:
            hi, khi = r, k
    elif r < 0.0 or slope > 0.0:
        if r > lo:
            lo, klo = r, k
    return lo, klo, hi, khi


@njit(cache=True)
def _quad(A, B, C, k, lo, klo, hi, khi):
    """Fold the real roots of A s^2 + B s + C (stable form) into the bounds."""
    disc = B * B - 4.0 * A * C
    if disc < 0.0:
        return lo, klo, hi, khi
    q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
    if A != 0.0:
        lo, klo, hi, khi = _bound(q / A, B, k, lo, klo, hi, khi)
    if q != 0.0:
        lo, klo, hi, khi = _bound(C / q, B, k, lo, klo, hi, khi)
    return lo, klo, hi, khi


@njit(cache=True)
def x_interval(p, R, base, top, e, nu, ns, lmin, lmax, cu, cs):
    """Bounds (lo, klo, hi, khi, status) of s with p + s e feasible; k = kind * 6 + leg.

    cu, cs: cosines of the cone limits.
    """
    d = leg_vectors(p, R, base, top)
    cu2, cs2 = cu * cu, cs * cs
    lo, klo, hi, khi = -_INF, -1, _INF, -1
    for i in range(6):
        de = d[i, 0] * e[0] + d[i, 1] * e[1] + d[i, 2] * e[2]
        dd = d[i, 0] ** 2 + d[i, 1] ** 2 + d[i, 2] ** 2
        # spherical cone axis in {C}: R ns_i
        m0 = R[0, 0] * ns[i, 0] + R[0, 1] * ns[i, 1] + R[0, 2] * ns[i, 2]
        m1 = R[1, 0] * ns[i, 0] + R[1, 1] * ns[i, 1] + R[1, 2] * ns[i, 2]
        m2 = R[2, 0] * ns[i, 0] + R[2, 1] * ns[i, 1] + R[2, 2] * ns[i, 2]
        dnu = d[i, 0] * nu[i, 0] + d[i, 1] * nu[i, 1] + d[i, 2] * nu[i, 2]
        dns = d[i, 0] * m0 + d[i, 1] * m1 + d[i, 2] * m2
        enu = nu[i, 0] * e[0] + nu[i, 1] * e[1] + nu[i, 2] * e[2]
        ens = m0 * e[0] + m1 * e[1] + m2 * e[2]
        Cmax = lmax[i] ** 2 - dd
        Cmin = dd - lmin[i] ** 2
        Cu = dnu * dnu - cu2 * dd
        Cs = dns * dns - cs2 * dd
        if Cmax < 0.0 or Cmin < 0.0 or Cu < 0.0 or Cs < 0.0 or dnu <= 0.0 or dns <= 0.0:
            return 0.0, -1, 0.0, -1, 1
        lo, klo, hi, khi = _quad(-1.0, -2.0 * de, Cmax, i, lo, klo, hi, khi)
        lo, klo, hi, khi = _quad(1.0, 2.0 * de, Cmin, 6 + i, lo, klo, hi, khi)
        lo, klo, hi, khi = _quad(enu * enu - cu2, 2.0 * (dnu * enu - cu2 * de), Cu, 12 + i, lo, klo, hi, khi)
        lo, klo, hi, khi = _quad(ens * ens - cs2, 2.0 * (dns * ens - cs2 * de), Cs, 18 + i, lo, klo, hi, khi)
    return lo, klo, hi, khi, 0


@njit(cache=True)
def _split(v, e):
    """v = par + perp; returns (par, perp, e x v)."""
    s = v[0] * e[0] + v[1] * e[1] + v[2] * e[2]
    par = np.array([s * e[0], s * e[1], s * e[2]])
    perp = v - par
    x = np.array([e[1] * v[2] - e[2] * v[1], e[2] * v[0] - e[0] * v[2], e[0] * v[1] - e[1] * v[0]])
    return par, perp, x


@njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _cubic_largest_root(a2, a1, a0):
    """Largest real root of m^3 + a2 m^2 + a1 m + a0 (Cardano / trigonometric form)."""
    P = a1 - a2 * a2 / 3.0
    Q = 2.0 * a2 ** 3 / 27.0 - a2 * a1 / 3.0 + a0
    disc = 0.25 * Q * Q + P ** 3 / 27.0
    if disc > 0.0:
        sq = math.sqrt(disc)
        u, v = -0.5 * Q + sq, -0.5 * Q - sq
        t = math.copysign(abs(u) ** (1.0 / 3.0), u) + math.copysign(abs(v) ** (1.0 / 3.0), v)
    elif P < 0.0:
        r = math.sqrt(-P / 3.0)
        arg = max(-1.0, min(1.0, -0.5 * Q / r ** 3))
        t = 2.0 * r * math.cos(math.acos(arg) / 3.0)
    else:
        t = 0.0
    m = t - a2 / 3.0
    for _ in range(2):  # polish
        f = ((m + a2) * m + a1) * m + a0
        df = (3.0 * m + 2.0 * a2) * m + a1
        if df != 0.0:
            m -= f / df
    return m


@njit(cache=True)
def quartic_real_roots(c4, c3, c2, c1, c0):
    """Real roots of c4 x^4 + ... + c0 by Ferrari's method, each polished by Newton.

    Returns (roots[4], count). Depressed form y^4 + p y^2 + q y + r with x = y - B/4; for
    q != 0 the resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0 has a root m > 0 and the quartic
    splits into y^2 -+ s y + (p/2 + m +- q/(2 s)) with s = sqrt(2 m).
    """
    out = np.empty(4)
    n = 0
    B, C, D, E = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    p = C - 3.0 * B * B / 8.0
    q = D - 0.5 * B * C + B ** 3 / 8.0
    r = E - 0.25 * B * D + B * B * C / 16.0 - 3.0 * B ** 4 / 256.0
    quads = np.empty((2, 2))  # y^2 + k1 y + k0
    nq = 0
    if abs(q) < 1e-14 * (1.0 + abs(p) + abs(r)):
        disc = p * p - 4.0 * r
        if disc >= 0.0:
            for z in (0.5 * (-p + math.sqrt(disc)), 0.5 * (-p - math.sqrt(disc))):
                if z >= 0.0:
                    quads[nq, 0], quads[nq, 1] = 0.0, -z
                    nq += 1
    else:
        m = _cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q)
        if m > 0.0:
            sq = math.sqrt(2.0 * m)
            quads[0, 0], quads[0, 1] = -sq, 0.5 * p + m + 0.5 * q / sq
            quads[1, 0], quads[1, 1] = sq, 0.5 * p + m - 0.5 * q / sq
            nq = 2
    for j in range(nq):
        k1, k0 = quads[j, 0], quads[j, 1]
        disc = k1 * k1 - 4.0 * k0
        if disc < 0.0:
            # a near-double real root can come out slightly complex: keep its real part if it
            # is a root of the quartic to within rounding (checked after polishing below)
            if disc > -1e-10 * (1.0 + k1 * k1):
                disc = 0.0
            else:
                continue
        sq = math.sqrt(disc)
        for y in (0.5 * (-k1 + sq), 0.5 * (-k1 - sq)):
            x = y - 0.25 * B
            for _ in range(3):
                f = (((c4 * x + c3) * x + c2) * x + c1) * x + c0
                df = ((4.0 * c4 * x + 3.0 * c3) * x + 2.0 * c2) * x + c1
                if df == 0.0:
                    break
                x -= f / df
            out[n] = x
            n += 1
    return out, n


@njit(cache=True)
def yaw_interval(p, R, base, top, e, nu, ns, lmin, lmax, cu, cs, yaw_limit, neutral_R):
    """Bounds (lo, klo, hi, khi, status) of the rotation angle of {P} about e through its origin.

    cu, cs: cosines of the cone limits; the plate's yaw limit is constraint 24.
    """
    yaw0 = plate_yaw(R, neutral_R)
    if abs(yaw0) > yaw_limit:
        return 0.0, -1, 0.0, -1, 1
    lo, klo, hi, khi = -yaw_limit - yaw0, 24, yaw_limit - yaw0, 24
    K0 = np.empty(6)
    K1 = np.empty(6)
    K2 = np.empty(6)
    E = np.empty((12, 3))
    rate = np.empty(12)
    margin = np.empty(12)
    for i in range(6):
        w = p - base[i]
        b = mv(R, top[i])
        bpar, bperp, bx = _split(b, e)
        K0[i] = _dot(w, w) + _dot(b, b) + 2.0 * _dot(w, bpar)
        K1[i] = 2.0 * _dot(w, bperp)
        K2[i] = 2.0 * _dot(w, bx)
        dd = K0[i] + K1[i]
        if dd > lmax[i] ** 2 or dd < lmin[i] ** 2:
            return 0.0, -1, 0.0, -1, 1
        rho = math.hypot(K1[i], K2[i])
        phi = math.atan2(K2[i], K1[i])
        for kind in range(2):
            L2 = lmax[i] ** 2 if kind == 0 else lmin[i] ** 2
            if rho > 0.0:
                c = (L2 - K0[i]) / rho
                if abs(c) <= 1.0:
                    ac = math.acos(c)
                    slope = -K2[i] if kind == 0 else K2[i]
                    lo, klo, hi, khi = _bound(_wrap(phi + ac), slope, kind * 6 + i, lo, klo, hi, khi)
                    lo, klo, hi, khi = _bound(_wrap(phi - ac), slope, kind * 6 + i, lo, klo, hi, khi)
        m = mv(R, ns[i])
        mpar, mperp, mx = _split(m, e)
        E[i, 0] = _dot(w, nu[i]) + _dot(bpar, nu[i])
        E[i, 1] = _dot(bperp, nu[i])
        E[i, 2] = _dot(bx, nu[i])
        E[6 + i, 0] = _dot(w, mpar) + _dot(b, m)
        E[6 + i, 1] = _dot(w, mperp)
        E[6 + i, 2] = _dot(w, mx)
        nb = math.sqrt(_dot(bperp, bperp))
        rate[i] = nb / lmin[i]
        rate[6 + i] = nb / lmin[i] + math.sqrt(_dot(mperp, mperp))
        norm0 = math.sqrt(dd)
        for j in (i, 6 + i):
            cos_cone = cu if j < 6 else cs
            c0 = (E[j, 0] + E[j, 1]) / norm0
            if c0 < cos_cone:
                return 0.0, -1, 0.0, -1, 1
            margin[j] = math.acos(cos_cone) - math.acos(min(1.0, c0))
    window = max(hi, -lo)
    for j in range(12):
        if margin[j] > rate[j] * window:
            continue  # the cone angle cannot reach its limit inside the stroke window
        i = j % 6
        k = (cu if j < 6 else cs) ** 2
        E0, E1, E2 = E[j, 0], E[j, 1], E[j, 2]
        a0 = E0 * E0 + 0.5 * (E1 * E1 + E2 * E2) - k * K0[i]
        a1 = 2.0 * E0 * E1 - k * K1[i]
        b1 = 2.0 * E0 * E2 - k * K2[i]
        a2 = 0.5 * (E1 * E1 - E2 * E2)
        b2 = E1 * E2
        c4, c3, c2, c1, c0 = a0 - a1 + a2, 2 * b1 - 4 * b2, 2 * a0 - 6 * a2, 2 * b1 + 4 * b2, a0 + a1 + a2
        scale = max(abs(c4), abs(c3), abs(c2), abs(c1), abs(c0))
        if abs(c4) < 1e-14 * scale:
            continue  # pragma: no cover - a root at psi = pi, outside the window
        roots, nroots = quartic_real_roots(c4, c3, c2, c1, c0)
        for j2 in range(nroots):
            lo, klo, hi, khi = _bound(2.0 * math.atan(roots[j2]), b1 + 2.0 * b2, 12 + j, lo, klo, hi, khi)
    return lo, klo, hi, khi, 0


# --- controller tick -------------------------------------------------------------------------------


@njit(cache=True)
def carriage(aux, revolute, axis_local, Mrot, Mtrans):
    """Pose (o, Rc) of {C} in {0} at aux position ``aux``."""
    if not revolute:
        return Mtrans + mv(Mrot, aux * axis_local), Mrot.copy()
    return Mtrans.copy(), mm(Mrot, exp_so3_left(aux * axis_local, np.eye(3)))


@njit(cache=True)
def rotate_twist_in(Rc, t):
    """[Rc^T v; Rc^T w]."""
    out = np.empty(6)
    out[:3] = mv(Rc.T, t[:3])
    out[3:] = mv(Rc.T, t[3:])
    return out


def pack_geometry(P, margin, speed_margin, dt) -> np.ndarray:
    """The platform's constants as one flat array for :func:`tick` (numba dispatch cost grows
    with the number of arguments)."""
    M = P.carriage_placement
    scalars = [float(P.aux.kind == "revolute"), math.cos(P.universal_cone), math.cos(P.spherical_cone),
               P.universal_cone, P.spherical_cone, P.aux.lower, P.aux.upper, margin, speed_margin,
               P.aux.velocity, dt, P.yaw_limit]
    parts = [P.aux.axis_local, P.aux.axis, M.rotation, M.translation, P.base_anchors, P.top_anchors,
             P.universal_axes, P.spherical_axes, P.length_min, P.length_max, P.neutral_position,
             P.neutral_rotation, P.leg_velocity, scalars]
    return np.ascontiguousarray(np.concatenate([np.ravel(np.asarray(x, float)) for x in parts]))


@njit(cache=True)
def _unpack(geo):
    """The views of :func:`pack_geometry`'s array, in its order (contiguous slices: reshaping them
    copies nothing)."""
    i = 0
    axis_local = geo[i:i + 3]
    i += 3
    axis = geo[i:i + 3]
    i += 3
    Mrot = geo[i:i + 9].reshape(3, 3)
    i += 9
    Mtrans = geo[i:i + 3]
    i += 3
    base = geo[i:i + 18].reshape(6, 3)
    i += 18
    top = geo[i:i + 18].reshape(6, 3)
    i += 18
    nu = geo[i:i + 18].reshape(6, 3)
    i += 18
    ns = geo[i:i + 18].reshape(6, 3)
    i += 18
    lmin = geo[i:i + 6]
    i += 6
    lmax = geo[i:i + 6]
    i += 6
    neutral_p = geo[i:i + 3]
    i += 3
    neutral_R = geo[i:i + 9].reshape(3, 3)
    i += 9
    vleg = geo[i:i + 6]
    i += 6
    sc = geo[i:i + 12]
    return (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg, sc)


@njit(cache=True)
def tick_state(aux, pw, p, R, geo):
    """Everything the next tick needs from the state: J_inv, lengths, the aux share, QP bounds,
    the exact interval, the workspace ratios and the plate-yaw row of the QP. Status 1 if the pose
    is infeasible."""
    (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg,
     sc) = _unpack(geo)
    revolute = sc[0] > 0.5
    cu, cs, aux_lo, aux_hi, margin, speed_margin, vaux, dt = sc[1], sc[2], sc[5], sc[6], sc[7], sc[8], sc[9], sc[10]
    J, L = inverse_jacobian(p, R, base, top)
    if revolute:
        lo, klo, hi, khi, status = yaw_interval(p, R, base, top, axis_local, nu, ns, lmin, lmax, cu, cs,
                                                sc[11], neutral_R)
        h = plate_yaw(R, neutral_R)
    else:
        lo, klo, hi, khi, status = x_interval(p, R, base, top, axis_local, nu, ns, lmin, lmax, cu, cs)
        h = _dot(p - neutral_p, axis_local)
    lo += h
    hi += h
    ws_plat = 2.0 * (h - lo) / (hi - lo) - 1.0 if hi > lo else 0.0
    ws_aux = 2.0 * (aux - aux_lo) / (aux_hi - aux_lo) - 1.0
    o, Rc = carriage(aux, revolute, axis_local, Mrot, Mtrans)
    cw = np.zeros(6)
    if revolute:
        r = pw - o
        cw[0] = axis[1] * r[2] - axis[2] * r[1]
        cw[1] = axis[2] * r[0] - axis[0] * r[2]
        cw[2] = axis[0] * r[1] - axis[1] * r[0]
        cw[3:] = axis
    else:
        cw[:3] = axis
    cw_C = rotate_twist_in(Rc, cw)
    share = mv(J, cw_C)
    # the plate's yaw rate, linearised: yaw' = g . w_C with g the last row of the rpy-rate map
    Rr = mm(R, neutral_R.T)
    cth = math.hypot(Rr[0, 0], Rr[1, 0])
    sth = -Rr[2, 0]
    yaw = h if revolute else plate_yaw(R, neutral_R)
    g = np.zeros(3)
    if cth > 1e-9:
        g[0] = math.cos(yaw) * sth / cth
        g[1] = math.sin(yaw) * sth / cth
    g[2] = 1.0
    ylim = sc[11] - 1e-3  # a milliradian kept free: the exact check absorbs the linearisation there
    yaw_row = np.empty(4)  # [coefficient of the aux rate (per unit), bound lo, bound hi, yaw]
    yaw_row[0] = -(g[0] * cw_C[3] + g[1] * cw_C[4] + g[2] * cw_C[5])
    yaw_row[1] = min(0.0, (-ylim - yaw) / dt)
    yaw_row[2] = max(0.0, (ylim - yaw) / dt)
    yaw_row[3] = yaw
    lb = np.empty(7)
    ub = np.empty(7)
    va = speed_margin * vaux
    lb[0] = max(-va, min(0.0, (aux_lo - aux) / dt))
    ub[0] = min(va, max(0.0, (aux_hi - aux) / dt))
    for i in range(6):
        vl = speed_margin * vleg[i]
        lb[1 + i] = max(-vl, min(0.0, (lmin[i] + margin - L[i]) / dt))
        ub[1 + i] = min(vl, max(0.0, (lmax[i] - margin - L[i]) / dt))
    return J, L, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status


@njit(cache=True)
def advance(aux, pw, Rw, t, s, a_rate, L_prev, geo):
    """The state after a tick with aux rate ``a_rate`` and payload twist ``s t``, and whether every
    stroke, cone, leg speed and aux limit holds exactly there."""
    (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg,
     sc) = _unpack(geo)
    revolute = sc[0] > 0.5
    cone_u, cone_s, aux_lo, aux_hi, dt = sc[3], sc[4], sc[5], sc[6], sc[10]
    aux1 = aux + a_rate * dt
    pw1 = pw + s * t[:3] * dt
    w = s * t[3:] * dt
    Rw1 = exp_so3_left(w, Rw)
    o, Rc = carriage(aux1, revolute, axis_local, Mrot, Mtrans)
    p1 = mv(Rc.T, pw1 - o)
    R1 = mm(Rc.T, Rw1)
    ok = aux_lo <= aux1 <= aux_hi
    L1 = lengths(p1, R1, base, top)
    if ok:
        excess = worst_violation(p1, R1, base, top, nu, ns, lmin, lmax, cone_u, cone_s, sc[11], neutral_R)[0]
        ok = excess <= 0.0
    if ok:
        for i in range(6):
            if abs(L1[i] - L_prev[i]) > vleg[i] * dt * (1.0 + 1e-9):
                ok = False
    return ok, aux1, pw1, Rw1, p1, R1, L1


@njit(cache=True)
def command_share(J, Rc, t, w, lb, ub, g):
    """Leg rates ``u`` of the command with the aux held, its pre-scale ``kappa >= 1`` (no ``s``
    above ``1/kappa`` is feasible: each leg needs ``s |u_i| <= range_i + |w_i| range_aux``, a
    range the larger of a box's width and its farther end),
    whether ``t`` is finite, and the plate's yaw rate per unit command (``g . w_C``)."""
    finite = True
    for k in range(6):
        if not math.isfinite(t[k]):
            finite = False
    tC = rotate_twist_in(Rc, t)
    u = mv(J, tC)
    yaw_s = g[0] * tC[3] + g[1] * tC[4] + g[2] * tC[5]
    kappa = 1.0
    # a box that holds zero bounds |rate| by its width; one away from zero (acceleration limits)
    # by its farther end
    ra = max(ub[0] - lb[0], abs(lb[0]), abs(ub[0]))
    for i in range(6):
        cap = max(ub[1 + i] - lb[1 + i], abs(lb[1 + i]), abs(ub[1 + i])) + abs(w[i]) * ra
        need = abs(u[i])
        if need > kappa * cap:
            kappa = need / cap if cap > 0.0 else 1e300
    return u, kappa, finite, yaw_s


@njit(cache=True)
def accel_bounds(lb, ub, rates, a, pos, lo, hi, dt, b):
    """The allocation QP's rate bounds ``lb, ub`` (aux, legs) within the acceleration limits
    ``a``: within ``a dt`` of the last ``rates``, and no faster towards the end of the band
    ``[lo, hi]`` than stops in it -- ``v <= a (sqrt(b^2 + 2 d / a) - b)`` for the distance ``d`` left
    from ``pos``, ``b`` holding the tick and the jerk's ramp. Where that leaves nothing, the window
    nearest the position and speed box, within it."""
    lb2 = np.empty(7)
    ub2 = np.empty(7)
    for i in range(7):
        w_lo, w_hi = rates[i] - a[i] * dt, rates[i] + a[i] * dt
        d_up, d_down = max(hi[i] - pos[i], 0.0), max(pos[i] - lo[i], 0.0)
        up = a[i] * (math.sqrt(b[i] * b[i] + 2.0 * d_up / a[i]) - b[i])
        down = a[i] * (math.sqrt(b[i] * b[i] + 2.0 * d_down / a[i]) - b[i])
        lo2 = max(lb[i], max(w_lo, -down))
        hi2 = min(ub[i], min(w_hi, up))
        if lo2 > hi2:
            lo2 = min(max(w_lo, lb[i]), ub[i])
            hi2 = min(max(w_hi, lb[i]), ub[i])
        lb2[i], ub2[i] = lo2, hi2
    return lb2, ub2


BAND_TOL = 1e-10  # m: a leg this far past its margin band is in it (the QP's own tolerance, 1e-10 m/s, times dt)


@njit(cache=True)
def band_excess(L1, L0, z_legs, dt, lmin, lmax, margin):
    """Whether a leg leaves the margin band by more than ``BAND_TOL`` (or goes further out than it
    was), and the second-order error ``L1 - (L0 + z dt)`` of the linear prediction."""
    out = False
    delta = np.empty(6)
    inner = margin - BAND_TOL
    for i in range(6):
        delta[i] = L1[i] - (L0[i] + z_legs[i] * dt)
        if (L1[i] > lmax[i] - inner and L1[i] > L0[i]) or (L1[i] < lmin[i] + inner and L1[i] < L0[i]):
            out = True
    return out, delta


@njit(cache=True)
def check_step(aux, pw, Rw, t, s, a_rate, L_prev, z_legs, use_z, geo):
    """:func:`advance` and the margin-band test in one call (each numba call costs microseconds of
    dispatch): ``(code, delta, state)``, code 0 taken, 1 refused by a hard limit, 2 leaves the
    margin band (``delta`` is then the second-order leg error of the prediction ``z_legs``). The
    new state's :func:`tick_state` is the caller's to ask for, for the step it takes."""
    ok, aux1, pw1, Rw1, p1, R1, L1 = advance(aux, pw, Rw, t, s, a_rate, L_prev, geo)
    (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg,
     sc) = _unpack(geo)
    zl = z_legs if use_z else np.zeros(6)
    out, delta = band_excess(L1, L_prev, zl, sc[10], lmin, lmax, sc[7])
    code = 0 if (ok and not out) else (1 if not ok else 2)
    return code, delta, (aux1, pw1, Rw1, p1, R1)


@njit(cache=True)
def qp_rows(A, lb_qp, ub_qp, C, c_lo, c_hi, w, share, kappa, lb, ub, yaw_a, yaw_s, yaw_lo, yaw_hi, hard):
    """The allocation QP's entries but the strategy's rate (:meth:`rss_pin.solvers.qp.AllocationQP.set_rate`
    writes that): the equality's aux column ``w`` and command column ``-share / kappa`` (and the
    hard row's aux entry), the rate bounds, the yaw row."""
    C[0, 0], C[0, 7], c_lo[0], c_hi[0] = yaw_a, yaw_s, yaw_lo, yaw_hi
    for i in range(6):
        A[i, 0] = w[i]
        A[i, 7] = -share[i] / kappa
    if hard:
        A[6, 0] = 1.0
    for i in range(7):
        lb_qp[i] = lb[i]
        ub_qp[i] = ub[i]


@njit(cache=True)
def track_rates(aux1, aux0, L1, L0, dt, linear, rates, lin_err, err_last, valid):
    """After a step: the exact rates (from the positions) into ``rates``, and the next step's
    predicted second-order difference of the legs from the linear model's ``linear`` into
    ``lin_err`` (extrapolated from this step's and, when ``valid``, the last one's, ``err_last``,
    which becomes this step's)."""
    rates[0] = (aux1 - aux0) / dt
    for i in range(6):
        rates[1 + i] = (L1[i] - L0[i]) / dt
        e = rates[1 + i] - linear[i]
        lin_err[i] = 2.0 * e - err_last[i] if valid else e
        err_last[i] = e


@njit(cache=True)
def backtrack(aux, pw, Rw, t, s, a_rate, L_prev, geo):
    """The controller's backtracking along a refused step, in one call: ``lam = 1/2, 1/4, ...``
    while ``lam > 1e-3``, the first ``lam`` whose step ``(lam s, lam a_rate)`` passes every check of
    :func:`check_step` (without a QP prediction). Returns ``(lam, state)``, ``lam = 0`` if none
    passes (``state`` is then that of the last try)."""
    zl = np.zeros(6)
    lam = 0.5
    while True:
        code, delta, state = check_step(aux, pw, Rw, t, lam * s, lam * a_rate, L_prev, zl, False, geo)
        if code == 0:
            return lam, state
        lam *= 0.5
        if not lam > 1e-3:
            return 0.0, state


# --- the controller's tick context in one array -----------------------------------------------------
# What :func:`tick_state` gives a state, and the rate tracking, kept in one flat array per
# controller (the Controller's context views it): a tick's compiled calls read and write it in
# place instead of boxing a dozen new arrays (each numba call costs microseconds of dispatch).
X_Q, X_J, X_L, X_SH, X_LB, X_UB = 0, 7, 1, 43, 49, 56  # [aux, l1..l6] (X_L: the lengths), J_inv, shares, bounds
X_LO, X_HI, X_H, X_WSP, X_WSA, X_RC, X_G, X_YAW, X_ST = 63, 64, 65, 66, 67, 68, 77, 80, 84
X_RT, X_LE, X_EL = 85, 92, 98  # the last rates (aux, legs), the legs' predicted and last second-order errors
X_LBQ, X_UBQ, X_U, X_KAPPA, X_YAWS = 104, 111, 118, 124, 125  # this tick's QP bounds, command share, pre-scale
X_PW, X_RW, X_P, X_R = 126, 129, 138, 141  # the state: the payload's pose in {0}, the plate's in {C} (aux: X_Q)
X_SIZE = 150


@njit(cache=True)
def _store_state(X, aux, J, L, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status):
    X[X_Q] = aux
    for i in range(6):
        X[X_L + i] = L[i]
        X[X_SH + i] = share[i]
        for j in range(6):
            X[X_J + 6 * i + j] = J[i, j]
    for i in range(7):
        X[X_LB + i] = lb[i]
        X[X_UB + i] = ub[i]
    X[X_LO], X[X_HI], X[X_H], X[X_WSP], X[X_WSA] = lo, hi, h, ws_plat, ws_aux
    for i in range(3):
        X[X_G + i] = g[i]
        for j in range(3):
            X[X_RC + 3 * i + j] = Rc[i, j]
    for i in range(4):
        X[X_YAW + i] = yaw_row[i]
    X[X_ST] = status


@njit(cache=True)
def tick_state_into(aux, pw, p, R, geo, X):
    """:func:`tick_state` of the state into the context array ``X``; returns its status."""
    (J, L, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status) = tick_state(aux, pw, p, R, geo)
    _store_state(X, aux, J, L, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status)
    return status


@njit(cache=True)
def prepare_qp(X, t, valid, acc, use_acc, dt, A, lb_qp, ub_qp, C, c_lo, c_hi, hard):
    """The tick's QP up to the strategy's rate, in one call: the rate bounds (within the
    acceleration limits ``acc`` = [a, band lo, band hi, b] when ``use_acc``, :func:`accel_bounds`),
    the legs' shifted by the predicted second-order difference (when ``valid``) and
    :func:`command_share` within them (into ``X``'s X_LBQ, X_UBQ, X_U, X_KAPPA, X_YAWS); the QP's
    equality, bounds and yaw row filled (:func:`qp_rows`), but for the rate's entries (the
    caller's, once the strategy has given it). Returns whether ``t`` is finite (the problem's
    feasibility is the solve's to check, where the closed form does not take it:
    :meth:`rss_pin.solvers.qp.AllocationQP.solve`)."""
    lb = X[X_LB:X_LB + 7]
    ub = X[X_UB:X_UB + 7]
    if use_acc:
        lb, ub = accel_bounds(lb, ub, X[X_RT:X_RT + 7], acc[0:7], X[X_Q:X_Q + 7], acc[7:14], acc[14:21], dt,
                              acc[21:28])
    J = X[X_J:X_J + 36].reshape(6, 6)
    Rc = X[X_RC:X_RC + 9].reshape(3, 3)
    w = X[X_SH:X_SH + 6]
    lbq = X[X_LBQ:X_LBQ + 7]
    ubq = X[X_UBQ:X_UBQ + 7]
    for i in range(7):
        lbq[i] = lb[i]
        ubq[i] = ub[i]
    if valid:
        for i in range(6):
            lbq[1 + i] -= X[X_LE + i]
            ubq[1 + i] -= X[X_LE + i]
    u, kappa, finite, yaw_s = command_share(J, Rc, t, w, lbq, ubq, X[X_G:X_G + 3])
    for i in range(6):
        X[X_U + i] = u[i]
    X[X_KAPPA] = kappa
    X[X_YAWS] = yaw_s
    qp_rows(A, lb_qp, ub_qp, C, c_lo, c_hi, w, u, kappa, lbq, ubq, X[X_YAW], yaw_s / kappa, X[X_YAW + 1],
             X[X_YAW + 2], hard)
    return finite


@njit(cache=True)
def accept_into(t, z, geo, dt, valid, X, delta_out):
    """The controller's step from the QP's solution ``z`` in one call: the scale ``s`` (of the
    command ``t``, undoing the pre-scale) and the aux rate within its bounds (both from
    :func:`prepare_qp`, in ``X``); the exact step from the state in ``X`` at ``s = 1`` when ``z`` is
    within the solver's tolerance of it, else at ``s`` (:func:`check_step`). For a step taken, the
    new state, its :func:`tick_state` and the rates' tracking (:func:`track_rates`) are written
    into ``X`` in place; a step refused leaves it as it was. ``(ok, s, a_rate, code)`` of the last
    try, and its second-order leg error into ``delta_out`` when ``code`` is 2."""
    kappa = X[X_KAPPA]
    s = min(1.0, max(0.0, z[7])) / kappa
    a_rate = min(X[X_UBQ], max(X[X_LBQ], z[0]))
    z_legs = z[1:7]
    aux = X[X_Q]
    pw = X[X_PW:X_PW + 3]
    Rw = X[X_RW:X_RW + 9].reshape(3, 3)
    L = X[X_L:X_L + 6].copy()
    ok = False
    code, delta, state = check_step(aux, pw, Rw, t, 1.0 if s >= 1.0 - 1e-6 else s, a_rate, L, z_legs, True, geo)
    if code == 0:
        ok = True
        if s >= 1.0 - 1e-6:
            s = 1.0
    elif s >= 1.0 - 1e-6 and s < 1.0:  # the full command refused: the QP's own scale
        code, delta, state = check_step(aux, pw, Rw, t, s, a_rate, L, z_legs, True, geo)
        ok = code == 0
    if ok:
        (J, L1, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status) = tick_state(
            state[0], state[1], state[3], state[4], geo)
        linear = np.empty(6)
        for i in range(6):
            linear[i] = s * X[X_U + i] - a_rate * X[X_SH + i]
        track_rates(state[0], aux, L1, L, dt, linear, X[X_RT:X_RT + 7], X[X_LE:X_LE + 6], X[X_EL:X_EL + 6], valid)
        _store_state(X, state[0], J, L1, share, lb, ub, lo, hi, h, ws_plat, ws_aux, Rc, g, yaw_row, status)
        store_pose(X, state[1], state[2], state[3], state[4])
    if code == 2:
        delta_out[:] = delta
    return ok, s, a_rate, code


@njit(cache=True)
def met_accept(H, g, A, lb, ub, C, yl, yu, hard, x, y, zm, t, geo, dt, valid, X, delta_out):
    """The controller's tick from the QP on, when the command can be met, in one call:
    :func:`qp_met` (into ``x``, ``y``, ``zm``) and, when it holds, :func:`accept_into` of its
    solution. ``(met, ok, s, a_rate, code)``; not met: ``(False, False, 0.0, 0.0, -1)``, ``X``
    untouched (the iterative solver's case)."""
    if not qp_met(H, g, A, lb, ub, C, yl, yu, hard, x, y, zm):
        return False, False, 0.0, 0.0, -1
    ok, s, a_rate, code = accept_into(t, x, geo, dt, valid, X, delta_out)
    return True, ok, s, a_rate, code


@njit(cache=True)
def store_pose(X, pw, Rw, p, R):
    """The controller's poses (the payload's in {0}, the plate's in {C}) into its context array."""
    for i in range(3):
        X[X_PW + i] = pw[i]
        X[X_P + i] = p[i]
        for j in range(3):
            X[X_RW + 3 * i + j] = Rw[i, j]
            X[X_R + 3 * i + j] = R[i, j]


# --- simulator loop ----------------------------------------------------------------------------------


@njit(cache=True)
def plate_from_joints(q, p, R, geo, tol):
    """Forward kinematics of ``q = [aux, l1..l6]`` from the guess ``(p, R)`` of {P} in {C}, and the
    plate's pose in {0}: ``(status, p, R, pw, Rw)`` (status as :func:`fk_newton`)."""
    (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg,
     sc) = _unpack(geo)
    p1, R1, it, err, status = fk_newton(q[1:], p, R, base, top, tol, 30)
    o, Rc = carriage(q[0], sc[0] > 0.5, axis_local, Mrot, Mtrans)
    return status, p1, R1, o + mv(Rc, p1), mm(Rc, R1)


@njit(cache=True)
def _skew(x):
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


@njit(cache=True)
def body_wrench(pi, R_0S, v, a, g):
    """Newton-Euler of one rigid body (what Pinocchio's RNEA gives for a one-body tree): the wrench
    ``[f; tau]`` in {S}, about its origin, that moves the body of dynamic parameters ``pi`` (about
    the origin of {S}) with the body twist ``v`` and spatial acceleration ``a`` of {S}, gravity ``g``
    in {0}: ``f = m abar + alpha x h + w x (w x h)``, ``tau = I_O alpha + w x I_O w + h x abar``
    with ``abar = a_lin + w x v_lin - R^T g`` and ``h = m c``."""
    m = pi[0]
    h = pi[1:4]
    I_O = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    w = v[3:]
    al = a[3:]
    abar = a[:3] + cross3(w, v[:3]) - mv(R_0S.T, g)
    out = np.empty(6)
    out[:3] = m * abar + cross3(al, h) + cross3(w, cross3(w, h))
    out[3:] = mv(I_O, al) + cross3(w, mv(I_O, w)) + cross3(h, abar)
    return out


@njit(cache=True, inline="always")
def _row3(A, i, x0, x1, x2):
    """``(A x)_i`` of a 3-vector given as numbers, summed as :func:`mv` does."""
    acc = 0.0
    acc += A[i, 0] * x0
    acc += A[i, 1] * x1
    acc += A[i, 2] * x2
    return acc


@njit(cache=True, inline="always")
def _col3(A, i, x0, x1, x2):
    """``(A^T x)_i``, summed as :func:`mv` does on ``A.T``."""
    acc = 0.0
    acc += A[0, i] * x0
    acc += A[1, i] * x1
    acc += A[2, i] * x2
    return acc


@njit(cache=True, inline="always")
def _omega3(R, Iinv, L0, L1, L2):
    """The angular velocity ``R I^-1 R^T L`` as three numbers (no array; :func:`mv`'s sums)."""
    t0, t1, t2 = _col3(R, 0, L0, L1, L2), _col3(R, 1, L0, L1, L2), _col3(R, 2, L0, L1, L2)
    s0, s1, s2 = _row3(Iinv, 0, t0, t1, t2), _row3(Iinv, 1, t0, t1, t2), _row3(Iinv, 2, t0, t1, t2)
    return _row3(R, 0, s0, s1, s2), _row3(R, 1, s0, s1, s2), _row3(R, 2, s0, s1, s2)


@njit(cache=True, inline="always")
def _any_nonzero(a0, a1, a2):
    """``np.abs([a0, a1, a2]).max() > 0`` (``False`` with a NaN, whose maximum is NaN)."""
    if a0 != a0 or a1 != a1 or a2 != a2:
        return False
    return abs(a0) > 0.0 or abs(a1) > 0.0 or abs(a2) > 0.0


@njit(cache=True)
def _exp_so3_left_into(w0, w1, w2, R, E, out):
    """:func:`exp_so3_left` of ``w = (w0, w1, w2)`` into ``out`` (``E`` a 3x3 scratch): the same
    arithmetic in the same order, no new array."""
    th2 = w0 * w0 + w1 * w1 + w2 * w2
    if th2 < 1e-16:
        a, b = 1.0, 0.5
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    d = 1.0 - b * th2
    w = (w0, w1, w2)
    for i in range(3):
        for j in range(3):
            E[i, j] = b * w[i] * w[j] + (d if i == j else 0.0)
    E[0, 1] -= a * w2
    E[0, 2] += a * w1
    E[1, 0] += a * w2
    E[1, 2] -= a * w0
    E[2, 0] -= a * w1
    E[2, 1] += a * w0
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for q in range(3):
                acc += E[i, q] * R[q, j]
            out[i, j] = acc


@njit(cache=True)
def body_step(c, v, R, L, Iinv, mass, W, Phi, Gam, origin, h):
    """One held-wrench step of a rigid body (:meth:`rss_pin.simulator.bodies.Body.step`): the
    translation by the exact propagator ``Phi, Gam`` under ``f / m``, the momentum ``L + tau h``,
    the rotation by three fixed-point passes of the implicit midpoint. Written out so that it makes
    no array but the four it returns and one scratch (a call of it is in every tick, sixteen in a
    tick of contact sub-steps)."""
    f0, f1, f2 = W[0] / mass, W[1] / mass, W[2] / mass
    c1 = np.empty(3)
    v1 = np.empty(3)
    for i in range(6):
        acc = 0.0
        for j in range(3):
            acc += Phi[i, j] * (c[j] - origin[j])
        for j in range(3):
            acc += Phi[i, 3 + j] * v[j]
        y = acc + _row3(Gam, i, f0, f1, f2)
        if i < 3:
            c1[i] = y + origin[i]
        else:
            v1[i - 3] = y
    L1 = np.empty(3)
    for i in range(3):
        L1[i] = L[i] + W[3 + i] * h
    a0, a1, a2 = _omega3(R, Iinv, L[0], L[1], L[2])
    R1 = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            R1[i, j] = R[i, j]
    if _any_nonzero(a0, a1, a2) or _any_nonzero(L1[0], L1[1], L1[2]):
        E = np.empty((3, 3))
        for _ in range(3):
            b0, b1, b2 = _omega3(R1, Iinv, L1[0], L1[1], L1[2])
            _exp_so3_left_into(0.5 * (a0 + b0) * h, 0.5 * (a1 + b1) * h, 0.5 * (a2 + b2) * h, R, E, R1)
    return c1, v1, R1, L1


@njit(cache=True)
def pair_step_held(ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, Wa, Wb, f, Ua, Ub, Phi, Gam, origin, h):
    """Both bodies' :func:`body_step` under the held wrenches ``Wa - f Ua`` and ``Wb - f Ub`` (a
    normal force ``f`` taken off what they would receive, ``U*`` a unit one's wrench on each), in
    one call: ``(state a, state b, the held wrenches' x forces)``."""
    Ha = np.empty(6)
    Hb = np.empty(6)
    for i in range(6):
        Ha[i] = Wa[i] - f * Ua[i]
        Hb[i] = Wb[i] - f * Ub[i]
    a = body_step(ca, va, Ra, La, Iia, ma, Ha, Phi, Gam, origin, h)
    b = body_step(cb, vb, Rb, Lb, Iib, mb, Hb, Phi, Gam, origin, h)
    return a, b, Ha[0], Hb[0]


@njit(cache=True)
def pair_units(tip, face, normal, half, ca, Ra, va, La, Iia, cb, Rb, vb, Lb, Iib, U):
    """:func:`pair_state`'s ``(d, dd, inside)``, its unit wrenches ``U_a``, ``U_b`` written into
    ``U[:6]``, ``U[6:]`` (no array to return: the loop's call)."""
    d, dd, _, _, _, inside, Ua, Ub = pair_state(tip, face, normal, half, ca, Ra, va, La, Iia, cb, Rb, vb, Lb, Iib)
    for i in range(6):
        U[i] = Ua[i]
        U[6 + i] = Ub[i]
    return d, dd, inside


@njit(cache=True)
def pair_step_held_into(ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, Wa, Wb, f, U, Phi, Gam, origin, h, tip,
                        face, normal, half, want_d):
    """:func:`pair_step_held` under ``W* - f U*`` (``U`` as :func:`pair_units` wrote it), written
    into the bodies' arrays; ``(the held wrenches' x forces, the contact's d after the step)`` (``d``
    computed if ``want_d``, else NaN)."""
    a, b, fa, fb = pair_step_held(ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, Wa, Wb, f, U[:6], U[6:], Phi, Gam,
                                  origin, h)
    _store_body(ca, va, Ra, La, a[0], a[1], a[2], a[3])
    _store_body(cb, vb, Rb, Lb, b[0], b[1], b[2], b[3])
    d = np.nan
    if want_d:
        d = pair_state(tip, face, normal, half, ca, Ra, va, La, Iia, cb, Rb, vb, Lb, Iib)[0]
    return fa, fb, d


@njit(cache=True)
def _store_body(c, v, R, L, c1, v1, R1, L1):
    for i in range(3):
        c[i], v[i], L[i] = c1[i], v1[i], L1[i]
        for j in range(3):
            R[i, j] = R1[i, j]


@njit(cache=True)
def pair_advance_held(tip, face, normal, half, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, Wa, Wb, f, ready,
                      meeting, margin, Phi, Gam, origin, h, U):
    """The loop's tick of both bodies where the contact model does not act within it, in one call:
    their :func:`pair_state`, then -- unless the model is ``ready``, the tip is ``inside`` the face
    and ``d + |d'| h + margin > meeting`` (the surfaces may meet within the tick, which the caller
    then sub-steps, with the pair's state of the bodies as they are written into ``U``: the unit
    wrenches ``U_a``, ``U_b`` in ``U[:6]``, ``U[6:12]``, the face's normal in {L} in ``U[12:15]``) --
    :func:`pair_step_held` under ``W* - f U*``, written into the bodies' arrays. Returns
    ``(stepped, the held wrenches' x forces)``."""
    d, dd, _, n, _, inside, Ua, Ub = pair_state(tip, face, normal, half, ca, Ra, va, La, Iia, cb, Rb, vb, Lb, Iib)
    if ready and inside and d + abs(dd) * h + margin > meeting:
        for i in range(6):
            U[i] = Ua[i]
            U[6 + i] = Ub[i]
        for i in range(3):
            U[12 + i] = n[i]
        return False, 0.0, 0.0
    a, b, fa, fb = pair_step_held(ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, Wa, Wb, f, Ua, Ub, Phi, Gam,
                                  origin, h)
    _store_body(ca, va, Ra, La, a[0], a[1], a[2], a[3])
    _store_body(cb, vb, Rb, Lb, b[0], b[1], b[2], b[3])
    return True, fa, fb


@njit(cache=True)
def _model_contact(ca, va, Ra, La, Iia, cb, vb, Rb, Lb, Iib, tip, face, normal, half, theta):
    """The contact model's wrenches on both bodies (:meth:`rss_pin.simulator.contact.PairGeometry.wrenches`)
    for ``theta = [k, c, b, n, d0, mu, slip]``: with ``n = 0`` the linear ``f = max(0, k d + c d' + b)``
    once ``k d + b > 0``, else the power law ``f = max(0, s^n (k + c d'))`` once ``s = d - d0 > 0``;
    and Coulomb's friction ``mu f`` against the tip's slip over the face, regularised below ``slip``
    [m/s] (``mu = 0``: none)."""
    Wa = np.zeros(6)
    Wb = np.zeros(6)
    rx = mv(Ra, tip)
    x = ca + rx
    f0 = cb + mv(Rb, face)
    n = mv(Rb, normal)
    d = np.dot(f0 - x, n)
    k, cc, b, nexp, d0 = theta[0], theta[1], theta[2], theta[3], theta[4]
    if (k * d + b if nexp == 0.0 else d - d0) <= 0.0:
        return Wa, Wb
    off = x - f0 - np.dot(x - f0, n) * n
    if np.abs(mv(Rb.T, off)).max() > half:
        return Wa, Wb
    wa = mv(Ra, mv(Iia, mv(Ra.T, La)))
    wb = mv(Rb, mv(Iib, mv(Rb.T, Lb)))
    vx = va + cross3(wa, rx)
    vf = vb + cross3(wb, x - cb)
    dd = np.dot(vf - vx, n)
    f = k * d + cc * dd + b if nexp == 0.0 else (d - d0) ** nexp * (k + cc * dd)
    if f <= 0.0:
        return Wa, Wb
    F = f * n
    mu = theta[5]
    if mu > 0.0:
        rel = vf - vx
        slip = -(rel - np.dot(rel, n) * n)
        s = math.sqrt(np.dot(slip, slip))
        if s > 0.0:
            F = F - (mu * f / max(s, theta[6])) * slip
    Wa[:3] = F
    Wa[3:] = cross3(x - ca, F)
    Wb[:3] = -F
    Wb[3:] = cross3(x - cb, -F)
    return Wa, Wb


@njit(cache=True)
def substep_pair(ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, held_a, held_b, tip, face, normal, half,
                 theta, Phi_h, Gam_h, Phi_2, Gam_2, origin, h, n):
    """``n`` explicit-midpoint sub-steps of length ``h`` of both bodies under held wrenches plus the
    contact model (:func:`rss_pin.simulator.bodies.advance_pair`); ``Phi_h, Gam_h`` the exact
    held-acceleration propagator over ``h``, ``Phi_2, Gam_2`` over ``h / 2``. Returns both states
    and the contact's mean wrench on the first body."""
    imp = np.zeros(6)
    for _ in range(n):
        Wa, Wb = _model_contact(ca, va, Ra, La, Iia, cb, vb, Rb, Lb, Iib, tip, face, normal, half, theta)
        ca2, va2, Ra2, La2 = body_step(ca, va, Ra, La, Iia, ma, held_a + Wa, Phi_2, Gam_2, origin, 0.5 * h)
        cb2, vb2, Rb2, Lb2 = body_step(cb, vb, Rb, Lb, Iib, mb, held_b + Wb, Phi_2, Gam_2, origin, 0.5 * h)
        Wa, Wb = _model_contact(ca2, va2, Ra2, La2, Iia, cb2, vb2, Rb2, Lb2, Iib, tip, face, normal, half, theta)
        ca, va, Ra, La = body_step(ca, va, Ra, La, Iia, ma, held_a + Wa, Phi_h, Gam_h, origin, h)
        cb, vb, Rb, Lb = body_step(cb, vb, Rb, Lb, Iib, mb, held_b + Wb, Phi_h, Gam_h, origin, h)
        imp += Wa * h
    return ca, va, Ra, La, cb, vb, Rb, Lb, imp / (n * h)


@njit(cache=True)
def log3(R):
    """The rotation vector of ``R`` (``exp([w]) = R``, ``|w| <= pi``), accurate at small angles
    (the angle from ``atan2``, not ``acos``) and near ``pi`` (from the symmetric part)."""
    vx, vy, vz = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    s2 = math.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin(th)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    th = math.atan2(0.5 * s2, c)
    w = np.empty(3)
    if th < 1e-4:
        f = 0.5 * (1.0 + th * th / 6.0)  # th / (2 sin th)
        w[0], w[1], w[2] = f * vx, f * vy, f * vz
    elif th < math.pi - 1e-3:
        f = th / s2
        w[0], w[1], w[2] = f * vx, f * vy, f * vz
    else:  # R + R^T = 2 c I + 2 (1 - c) k k^T: the axis from the largest diagonal, its sign from v
        oc = 1.0 - c
        i = 0
        if R[1, 1] > R[i, i]:
            i = 1
        if R[2, 2] > R[i, i]:
            i = 2
        k = np.empty(3)
        k[i] = math.sqrt(max(0.0, (R[i, i] - c) / oc))
        for j in range(3):
            if j != i:
                k[j] = 0.5 * (R[i, j] + R[j, i]) / (oc * k[i])
        n = math.sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2])
        if k[0] * vx + k[1] * vy + k[2] * vz < 0.0:
            n = -n
        w[0], w[1], w[2] = th * k[0] / n, th * k[1] / n, th * k[2] / n
    return w


@njit(cache=True)
def log6(R, p):
    """``[v; w]`` of the SE(3) logarithm of ``(R, p)`` (as ``pinocchio.log6``)."""
    w = log3(R)
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    if th2 < 1e-8:
        alpha = 1.0 / 12.0 + th2 / 720.0
    else:
        th = math.sqrt(th2)
        alpha = (1.0 - th * math.sin(th) / (2.0 * (1.0 - math.cos(th)))) / th2
    # V^-1 p = p - [w] p / 2 + alpha [w]^2 p
    wp0 = w[1] * p[2] - w[2] * p[1]
    wp1 = w[2] * p[0] - w[0] * p[2]
    wp2 = w[0] * p[1] - w[1] * p[0]
    ww0 = w[1] * wp2 - w[2] * wp1
    ww1 = w[2] * wp0 - w[0] * wp2
    ww2 = w[0] * wp1 - w[1] * wp0
    out = np.empty(6)
    out[0] = p[0] - 0.5 * wp0 + alpha * ww0
    out[1] = p[1] - 0.5 * wp1 + alpha * ww1
    out[2] = p[2] - 0.5 * wp2 + alpha * ww2
    out[3:] = w
    return out


@njit(cache=True)
def body_twist(R0, p0, R1, p1, h):
    """The constant body twist that carries ``(R0, p0)`` to ``(R1, p1)`` in ``h``:
    ``log6(T0^-1 T1) / h``."""
    return log6(mm(R0.T, R1), mv(R0.T, p1 - p0)) / h


# the servo of an axis (the lab's truth in the emulator, the loop's measured model of it): a first-order
# lag ``lag`` [s] in series with a second-order response of natural frequency ``omega`` [rad/s] and
# damping ratio ``zeta`` (each absent when zero). Its states are kept as deviations from the input
# u, whose slope r is held over a step: z = [y1 - u, x - u, x', r], with y1 the lag's output and x the
# second order's (the axis), so that the step is exact for the drives' piecewise-linear input.
SERVO_LAG, SERVO_OMEGA, SERVO_ZETA = 0, 1, 2


@njit(cache=True)
def expm_small(A):
    """``exp(A)`` of a small square matrix: a Taylor series of order 18 at a norm scaled below 1/2,
    squared back (its truncation error is below 1e-20 of the scaled norm)."""
    n = A.shape[0]
    norm = 0.0
    for i in range(n):
        row = 0.0
        for j in range(n):
            row += abs(A[i, j])
        norm = max(norm, row)
    squarings = 0
    while norm > 0.5:
        norm *= 0.5
        squarings += 1
    X = A / 2.0 ** squarings
    E = np.eye(n)
    term = np.eye(n)
    for k in range(1, 19):
        term = mm(term, X) / k
        E = E + term
    for _ in range(squarings):
        E = mm(E, E)
    return E


@njit(cache=True)
def servo_step_matrix(lag, omega, zeta, h):
    """The exact step over ``h`` of the servo's deviation states ``z = [y1 - u, x - u, x', r]`` (see
    the constants above): ``z(h) = M z(0)`` for an input of constant slope ``r``."""
    A = np.zeros((4, 4))
    if lag > 0.0:
        A[0, 0] = -1.0 / lag
        A[0, 3] = -1.0
    if omega > 0.0:
        A[1, 2] = 1.0
        A[1, 3] = -1.0
        A[2, 0] = omega * omega  # the second order follows the lag's output (or u itself: y1 - u stays 0)
        A[2, 1] = -omega * omega
        A[2, 2] = -2.0 * zeta * omega
    return expm_small(A * h)


@njit(cache=True)
def servo_steady(lag, omega, zeta, r, z):
    """The deviation states ``z[:3]`` of a servo that has long followed a ramp of slope ``r``: the lag
    ``r lag`` behind, the second order ``2 zeta r / omega`` behind that, moving at ``r``."""
    z[0] = -r * lag
    z[1] = z[0] - (2.0 * zeta * r / omega if omega > 0.0 else 0.0)
    z[2] = r if omega > 0.0 else 0.0


@njit(cache=True)
def servo_output(omega, z):
    """The axis' deviation from its input: the second order's when there is one, else the lag's."""
    return z[1] if omega > 0.0 else z[0]


# the loop's history of the commanded plate poses (simulator.loop._Commanded), one flat array:
# [count, the last pose's R (9) and p (3), the servo's model (lag, omega, zeta), its step matrices'
# cache (35: _cached_step_at), times (cap), rows (cap x M_W): each the commanded body twist over the
# tick that ends at its time, then the servo's deviation states at that time (6 x 3)]
M_N, M_R, M_P, M_SV, M_SC, M_T = 0, 1, 10, 13, 16, 51
M_W = 24


def grown(B, head: int, width: int) -> np.ndarray:
    """A history array ``[header (head), count at 0, times (cap), rows (cap x width)]``, full,
    copied into one of twice the capacity (:func:`cmd_push`'s and :func:`axes_push`'s)."""
    cap = (B.size - head) // (1 + width)
    n = int(B[0])
    new = np.zeros(head + 2 * (1 + width) * cap)
    new[:head + n] = B[:head + n]
    new[head + 2 * cap:head + 2 * cap + width * n] = B[head + cap:head + cap + width * n]
    return new


@njit(cache=True)
def dropped(B, head, width, k):
    """A history array of :func:`grown`'s layout with its first ``k`` entries dropped (the rest
    moved to the front, in place); returns the count left."""
    cap = (B.shape[0] - head) // (1 + width)
    n = int(B[0])
    T = B[head:head + cap]
    V = B[head + cap:head + (1 + width) * cap].reshape(cap, width)
    for i in range(n - k):
        T[i] = T[i + k]
        for c in range(width):
            V[i, c] = V[i + k, c]
    B[0] = n - k
    return n - k


@njit(cache=True)
def cmd_push(B, t, R, p):
    """The pose ``(R, p)`` commanded for ``t`` into the history ``B``, with the body twist over the
    tick since the last pose (zero for the first) and, when ``B[M_SV:]`` holds a servo model, the
    servo's states at ``t`` (:func:`servo_step_matrix`; a linear filter of each twist component,
    exact to first order in the tick's rotation), from a servo that followed the first twist in
    steady state. Returns whether ``B`` is now full."""
    cap = (B.shape[0] - M_T) // (1 + M_W)
    n = int(B[M_N])
    T = B[M_T:M_T + cap]
    V = B[M_T + cap:M_T + (1 + M_W) * cap].reshape(cap, M_W)
    for i in range(M_W):
        V[n, i] = 0.0
    if n > 0:
        h = t - T[n - 1]
        v = body_twist(B[M_R:M_R + 9].reshape(3, 3), B[M_P:M_P + 3], R, p, h)
        lag, omega, zeta = B[M_SV], B[M_SV + 1], B[M_SV + 2]
        for i in range(6):
            V[n, i] = v[i]
        if (lag > 0.0 or omega > 0.0) and h > 0.0:
            M = _cached_step_at(B, M_SC, lag, omega, zeta, h)
            z = np.empty(4)
            for i in range(6):
                e = V[n - 1, 6 + 3 * i:9 + 3 * i]
                if n == 1:
                    servo_steady(lag, omega, zeta, v[i], e)
                z[0], z[1], z[2], z[3] = e[0], e[1], e[2], v[i]
                z = mv(M, z)
                V[n, 6 + 3 * i], V[n, 7 + 3 * i], V[n, 8 + 3 * i] = z[0], z[1], z[2]
    T[n] = t
    B[M_N] = n + 1
    for i in range(3):
        B[M_P + i] = p[i]
        for j in range(3):
            B[M_R + 3 * i + j] = R[i, j]
    return n + 1 == cap


@njit(cache=True)
def _servo_lead(B, T, V, n, k, tq):
    """The servo's output deviations (6,) at ``tq`` within the tick that ends at ``T[k]``: its states
    at ``T[k - 1]`` stepped by ``tq - T[k - 1]`` under that tick's twist (zero before the history)."""
    out = np.zeros(6)
    if k < 1 or k >= n:
        return out
    lag, omega, zeta = B[M_SV], B[M_SV + 1], B[M_SV + 2]
    h = tq - T[k - 1]
    z = np.empty(4)
    if h >= T[k] - T[k - 1]:
        for i in range(6):
            z[0], z[1], z[2] = V[k, 6 + 3 * i], V[k, 7 + 3 * i], V[k, 8 + 3 * i]
            out[i] = servo_output(omega, z)
        return out
    M = _cached_step_at(B, M_SC, lag, omega, zeta, h)
    for i in range(6):
        z[0], z[1], z[2], z[3] = V[k - 1, 6 + 3 * i], V[k - 1, 7 + 3 * i], V[k - 1, 8 + 3 * i], V[k, i]
        out[i] = servo_output(omega, mv(M, z))
    return out


@njit(cache=True)
def cmd_motion(B, t, dt, out):
    """Body twist and acceleration of the commanded motion at ``t`` into ``out = [v, a]``: the
    twist over the last tick and its change (what the emulated drives' piecewise-linear motion
    has), interpolated between ticks -- through the servo model when ``B`` has one, the servo's
    lead over each interval added (exact at any fraction of a tick). The times asked for never go
    back, so what lies before them is dropped."""
    cap = (B.shape[0] - M_T) // (1 + M_W)
    n = int(B[M_N])
    T = B[M_T:M_T + cap]
    V = B[M_T + cap:M_T + (1 + M_W) * cap].reshape(cap, M_W)
    j = n - 1
    while j > 2 and T[j] > t + 1e-12:
        j -= 1
    if j > 8:
        n = dropped(B, M_T, M_W, j - 3)
        j = 3
    inside = j + 1 < n and T[j] < t
    if inside:
        s = (t - T[j]) / (T[j + 1] - T[j])
        for c in range(6):
            v1, v0, v2 = V[j, c], V[j - 1, c], V[j + 1, c]
            a1 = (v1 - v0) / dt
            a2 = (v2 - v1) / dt
            out[c] = v1 + s * (v2 - v1)
            out[6 + c] = a1 + s * (a2 - a1)
    else:
        for c in range(6):
            out[c] = V[j, c]
            out[6 + c] = (V[j, c] - V[j - 1, c]) / dt
    if B[M_SV] > 0.0 or B[M_SV + 1] > 0.0:
        # the servo's output deviation at t, a tick before and two: v over each interval gains its change
        if inside:
            e0 = _servo_lead(B, T, V, n, j + 1, t)
            e1 = _servo_lead(B, T, V, n, j, t - dt)
            e2 = _servo_lead(B, T, V, n, j - 1, t - 2.0 * dt) if j >= 2 else e1
        else:
            e0 = _servo_lead(B, T, V, n, j, T[j])
            e1 = _servo_lead(B, T, V, n, j - 1, T[j - 1]) if j >= 1 else e0
            e2 = _servo_lead(B, T, V, n, j - 2, T[j - 2]) if j >= 2 else e1
        for c in range(6):
            d0, d1 = (e0[c] - e1[c]) / dt, (e1[c] - e2[c]) / dt
            out[c] += d0
            out[6 + c] += (d0 - d1) / dt


# the emulated lab's state of one platform, one flat array updated in place (no per-tick boxing):
U_P, U_R, U_T, U_PW, U_RW, U_V, U_A, U_RL, U_PL, U_F, U_H = 0, 3, 12, 13, 16, 25, 31, 37, 46, 49, 55
U_SIZE = 56
# ... and its constants: T_L0, the sensor's placement in {P}, its 6x6 motion map, the hardware's
# dynamic parameters, gravity, the axes' encoder zero offsets and counts per unit, the plate
# assembly's dynamic parameters (about the origin of {P})
C_RL0, C_PL0, C_RPS, C_XSP, C_PI, C_G, C_ZERO, C_CPU, C_PLATE = 0, 9, 12, 21, 57, 67, 70, 77, 84
C_SIZE = 94


@njit(cache=True)
def _place_unit(q, st, geo, cst):
    """The plate from the joints ``q`` by forward kinematics warm-started from ``st``, and its
    pose in {0} and in {L}, into ``st``: ``(status, pw, Rw)`` (``st`` unchanged on a failure)."""
    status, p1, R1, pw, Rw = plate_from_joints(q, st[U_P:U_P + 3], st[U_R:U_R + 9].reshape(3, 3), geo, 1e-10)
    if status:
        return status, pw, Rw
    st[U_P:U_P + 3] = p1
    st[U_R:U_R + 9] = R1.ravel()
    RL0 = cst[C_RL0:C_RL0 + 9].reshape(3, 3)
    st[U_RL:U_RL + 9] = mm(RL0, Rw).ravel()
    st[U_PL:U_PL + 3] = mv(RL0, pw) + cst[C_PL0:C_PL0 + 3]
    return status, pw, Rw


@njit(cache=True)
def _moving_wrench(cst, Rw, v, a):
    """The wrench that moves the hardware of ``cst`` with the plate at ``Rw`` and its body motion
    ``v``, ``a`` (:func:`body_wrench` in {S}): minus its dynamic wrench on the sensor."""
    X = cst[C_XSP:C_XSP + 36].reshape(6, 6)
    return body_wrench(cst[C_PI:C_PI + 10], mm(Rw, cst[C_RPS:C_RPS + 9].reshape(3, 3)), mv(X, v), mv(X, a),
                       cst[C_G:C_G + 3])


@njit(cache=True)
def emulate_unit(q, t, st, geo, cst):
    """One platform of the emulated lab at ``t`` from its reached joints ``q``: the plate by
    forward kinematics (warm-started from ``st``), its body twist over the last sample and the
    twist's change, its pose in {L}, and the wrench its hardware's gravity and inertia put on the
    sensor (:class:`~rss_pin.zerog.payload.FastCompensator`'s ``dynamic_wrench``) -- all into ``st``
    (layout ``U_*``). Returns the forward kinematics' status."""
    status, pw, Rw = _place_unit(q, st, geo, cst)
    if status:
        return status
    v = np.zeros(6)
    a = np.zeros(6)
    t0 = st[U_T]
    h = 0.0
    if math.isfinite(t0):
        h = t - t0
        v = body_twist(st[U_RW:U_RW + 9].reshape(3, 3), st[U_PW:U_PW + 3], Rw, pw, h)
        # the twists are the means over the last two intervals: their change over the time between
        # the intervals' middles (samples at irregular times -- the network lab's -- included)
        h0 = st[U_H] if st[U_H] > 0.0 else h
        a = (v - st[U_V:U_V + 6]) / (0.5 * (h + h0))
    st[U_T] = t
    st[U_H] = h
    st[U_PW:U_PW + 3] = pw
    st[U_RW:U_RW + 9] = Rw.ravel()
    st[U_V:U_V + 6] = v
    st[U_A:U_A + 6] = a
    st[U_F:U_F + 6] = -_moving_wrench(cst, Rw, v, a)
    return 0


# one platform's axes in the emulated lab (simulator.emulator._Axes), one flat array: [count, servo
# output valid, its time, the output (7), the drive profile's valid, time, position (7), speed (7),
# the servo's states (7 x 3: the lag's output, the second order's position and speed), its step
# matrices for the last two step lengths (the slot to fill next, then each the length and the 4 x 4
# matrix), the command stream's times (cap) and targets (cap x 7)]
A_N, A_YV, A_TY, A_Y, A_LV, A_TL, A_QL, A_VL, A_S, A_MC, A_T = 0, 1, 2, 3, 10, 11, 12, 19, 26, 47, 82


@njit(cache=True)
def axes_push(B, t, q):
    """Target ``q`` (7,) for time ``t`` onto the axes' stream ``B``; returns whether it is full."""
    cap = (B.shape[0] - A_T) // 8
    n = int(B[A_N])
    B[A_T + n] = t
    for i in range(7):
        B[A_T + cap + 7 * n + i] = q[i]
    B[A_N] = n + 1
    return n + 1 == cap


@njit(cache=True)
def axes_stream(B, t, extrapolate, u, r):
    """The stream's command at ``t`` into ``u`` and its slope into ``r``: the targets interpolated
    linearly; before the first, the first; past the last, the last -- or, with ``extrapolate`` > 0
    (a drive that misses a setpoint), the last segment continued for up to that many seconds. The
    times asked for never go back, so the targets before the segment of ``t`` are dropped."""
    cap = (B.shape[0] - A_T) // 8
    n = int(B[A_N])
    if n == 0:
        raise ValueError("the axes have no command yet")
    T = B[A_T:A_T + cap]
    Q = B[A_T + cap:A_T + 8 * cap].reshape(cap, 7)
    if t <= T[0]:
        for c in range(7):
            u[c] = Q[0, c]
            r[c] = 0.0
        return
    if t >= T[n - 1]:
        if n > 2:
            n = dropped(B, A_T, 7, n - 2)
        if extrapolate > 0.0 and t > T[n - 1] and n > 1:
            going = t - T[n - 1] < extrapolate  # (past that, held: no slope)
            for c in range(7):
                slope = (Q[n - 1, c] - Q[n - 2, c]) / (T[n - 1] - T[n - 2])
                u[c] = Q[n - 1, c] + slope * min(t - T[n - 1], extrapolate)
                r[c] = slope if going else 0.0
        else:
            for c in range(7):
                u[c] = Q[n - 1, c]
                r[c] = 0.0
        return
    j = n - 1
    while T[j - 1] > t:
        j -= 1
    if j > 4:
        n = dropped(B, A_T, 7, j - 2)
        j = 2
    t0, t1 = T[j - 1], T[j]
    for c in range(7):
        slope = (Q[j, c] - Q[j - 1, c]) / (t1 - t0)
        u[c] = Q[j - 1, c] + slope * (t - t0)
        r[c] = slope


@njit(cache=True)
def _stream_value(B, t, extrapolate, u):
    """The stream's command at ``t`` into ``u`` as :func:`axes_stream`, reading only (it drops
    nothing): for the servo's steps between the times asked for."""
    cap = (B.shape[0] - A_T) // 8
    n = int(B[A_N])
    T = B[A_T:A_T + cap]
    Q = B[A_T + cap:A_T + 8 * cap].reshape(cap, 7)
    if t <= T[0]:
        for c in range(7):
            u[c] = Q[0, c]
        return
    if t >= T[n - 1]:
        run = min(t - T[n - 1], extrapolate) if extrapolate > 0.0 and n > 1 else 0.0
        for c in range(7):
            slope = (Q[n - 1, c] - Q[n - 2, c]) / (T[n - 1] - T[n - 2]) if run > 0.0 else 0.0
            u[c] = Q[n - 1, c] + slope * run
        return
    j = n - 1
    while T[j - 1] > t:
        j -= 1
    s = (t - T[j - 1]) / (T[j] - T[j - 1])
    for c in range(7):
        u[c] = Q[j - 1, c] + s * (Q[j, c] - Q[j - 1, c])


@njit(cache=True)
def _cached_step_at(B, at, lag, omega, zeta, h):
    """:func:`servo_step_matrix` for a step of ``h``, from a cache of the last two step lengths in
    ``B[at:at + 35]`` (the slot to fill next, then each the length and the 4 x 4 matrix), filled in
    turn: a delay off the tick's grid steps a servo by two lengths in turn."""
    for k in range(2):
        c = at + 1 + 17 * k
        if B[c] == h:
            return B[c + 1:c + 17].reshape(4, 4)
    k = int(B[at])
    B[at] = 1.0 - k
    c = at + 1 + 17 * k
    B[c] = h
    B[c + 1:c + 17] = servo_step_matrix(lag, omega, zeta, h).ravel()
    return B[c + 1:c + 17].reshape(4, 4)


@njit(cache=True)
def _cached_step(B, lag, omega, zeta, h):
    """:func:`_cached_step_at` of the axes' cache (``A_MC``)."""
    return _cached_step_at(B, A_MC, lag, omega, zeta, h)


@njit(cache=True)
def _next_target(B, t):
    """The first of the stream's target times after ``t`` (``inf`` past the last)."""
    n = int(B[A_N])
    for i in range(n):
        if B[A_T + i] > t:
            return B[A_T + i]
    return _INF


@njit(cache=True)
def axes_reached(B, t, servo, extrapolate, acc, use_acc, out):
    """Where the axes stand at ``t`` (into ``out``): the stream (:func:`axes_stream`) through the
    servo ``servo = [lag, omega, zeta]`` (a first-order lag in series with a second-order response,
    each none when zero; solved exactly over the interval for the ramp input, and at the first call
    in the steady state of the slope that led to ``t``), then, with ``use_acc`` (the network lab's
    drives), the drive's own profile: it
    follows that, never faster in acceleration than ``acc`` -- a late or missing setpoint is a
    bounded correction.

    The profile is a position loop on a square-root braking curve, in one step of ``h``: the
    reference's position ``y`` and velocity ``y'``; the error against where the reference carries
    the axis over the step, ``e = y - q - y' h``; the velocity wanted
    ``v = y' + sign(e) min(|e| / h, sqrt(2 (acc / 2) |e|))``, reached within ``acc h``. Within
    ``acc h^2`` of the reference it is exact (``q = y``); beyond, it closes the gap at up to the limit
    and brakes at half of it, so that it arrives without overshoot -- a law that only aims to
    reach ``y`` in one step (``v = e / h + y'``, clipped) arrives with the speed it gathered and
    overshoots as far, a limit cycle of the full acceleration that never dies out."""
    lag, omega, zeta = servo[SERVO_LAG], servo[SERVO_OMEGA], servo[SERVO_ZETA]
    u = np.empty(7)
    r = np.empty(7)
    y = B[A_Y:A_Y + 7]
    if lag <= 0.0 and omega <= 0.0:
        axes_stream(B, t, extrapolate, u, r)
        y = u
    elif B[A_YV] == 0.0:
        axes_stream(B, t - 1e-3, extrapolate, u, r)  # the slope that led here (the stream's, before t)
        before = u.copy()
        axes_stream(B, t, extrapolate, u, r)
        z = np.empty(3)
        for c in range(7):
            servo_steady(lag, omega, zeta, (u[c] - before[c]) / 1e-3, z)
            B[A_S + 3 * c] = u[c] + z[0]
            B[A_S + 3 * c + 1] = u[c] + z[1]
            B[A_S + 3 * c + 2] = z[2]
            y[c] = u[c] + servo_output(omega, z)
        B[A_YV], B[A_TY] = 1.0, t
    else:
        if B[A_TY] < t:
            # segment by segment of the stream between the last time and t, each of constant slope
            # (before axes_stream drops the targets that t has passed)
            t0 = B[A_TY]
            u0 = np.empty(7)
            u1 = np.empty(7)
            _stream_value(B, t0, extrapolate, u0)
            z = np.empty(4)
            while t0 < t:
                t1 = min(_next_target(B, t0), t)
                _stream_value(B, t1, extrapolate, u1)
                h = t1 - t0
                M = _cached_step(B, lag, omega, zeta, h)
                for c in range(7):
                    at = A_S + 3 * c
                    z[0], z[1], z[2], z[3] = B[at] - u0[c], B[at + 1] - u0[c], B[at + 2], (u1[c] - u0[c]) / h
                    z = mv(M, z)
                    B[at], B[at + 1], B[at + 2] = u1[c] + z[0], u1[c] + z[1], z[2]
                    y[c] = u1[c] + servo_output(omega, z)
                    u0[c] = u1[c]
                t0 = t1
            B[A_TY] = t
        axes_stream(B, t, extrapolate, u, r)
    if not use_acc:
        for c in range(7):
            out[c] = y[c]
        return
    ql = B[A_QL:A_QL + 7]
    vl = B[A_VL:A_VL + 7]
    if B[A_LV] == 0.0 or t <= B[A_TL]:
        for c in range(7):
            ql[c] = y[c]
            vl[c] = 0.0
            out[c] = y[c]
        B[A_LV], B[A_TL] = 1.0, t
        return
    h = t - B[A_TL]
    for c in range(7):
        ry = r[c] if lag <= 0.0 and omega <= 0.0 else _servo_rate(B, c, u[c], lag, omega)  # the reference's at t
        e = y[c] - ql[c] - ry * h
        a = acc[c]
        v = ry + math.copysign(min(abs(e) / h, math.sqrt(a * abs(e))), e)  # (sqrt(2 (a / 2) |e|))
        vl[c] = vl[c] + min(max(v - vl[c], -a * h), a * h)
        ql[c] = ql[c] + vl[c] * h
        out[c] = ql[c]
    B[A_TL] = t


@njit(cache=True)
def axes_replay(B, times, servo, out):
    """:func:`axes_reached` at each of ``times`` (increasing) into the rows of ``out``: the joints a
    lab of this delay (the stream's) and ``servo`` reaches (:func:`rss_pin.simulator.response.replay`)."""
    none = np.zeros(7)
    row = np.empty(7)
    for i in range(times.shape[0]):
        axes_reached(B, times[i], servo, 0.0, none, False, row)
        for c in range(7):
            out[i, c] = row[c]


@njit(cache=True)
def _servo_rate(B, c, u, lag, omega):
    """The speed of axis ``c``'s servo output (:func:`axes_reached`'s states), input ``u`` now."""
    if omega > 0.0:
        return B[A_S + 3 * c + 2]
    return (u - B[A_S + 3 * c]) / lag


@njit(cache=True)
def axes_push_counts(B, t, counts, cst):
    """:func:`axes_push` of targets given in encoder counts (positions by the constants' zero
    offsets and counts per unit, as :func:`from_counts`)."""
    return axes_push(B, t, from_counts(counts, cst[C_ZERO:C_ZERO + 7], cst[C_CPU:C_CPU + 7]))


@njit(cache=True)
def _emulate_side(B, t, servo, extrapolate, acc, use_acc, st, geo, cst, noise, at, counts):
    """One platform of the emulated lab at ``t``: where its axes stand (:func:`axes_reached`),
    :func:`emulate_unit` there, and the encoder counts of those positions plus the encoder noise
    ``noise[at:at + 7]`` (into ``counts``). Returns the forward kinematics' status."""
    q = np.empty(7)
    axes_reached(B, t, servo, extrapolate, acc, use_acc, q)
    status = emulate_unit(q, t, st, geo, cst)
    if status:
        return status
    for i in range(7):
        q[i] += noise[at + i]
    _counts_into(q, cst[C_ZERO:C_ZERO + 7], cst[C_CPU:C_CPU + 7], counts)
    return 0


# the emulated lab's noise of one sample (emulate_pair's ``noise``): per side NOISE_SIDE values, the
# wrench's 6 standard normals from NOISE_WRENCH, then the encoders' 7 noises from NOISE_ENCODER
NOISE_WRENCH, NOISE_ENCODER, NOISE_SIDE = 0, 6, 13
NOISE_SIZE = 2 * NOISE_SIDE


@njit(cache=True)
def emulate_pair(t, Bc, servo_c, ext_c, acc_c, use_c, stc, geoc, cstc, Bt, servo_t, ext_t, acc_t, use_t, stt, geot,
                 cstt, k, prev, contact, out, noise, noisy, sd, resolution, bias_c, bias_t, counts_c, counts_t,
                 wrench_c, wrench_t):
    """A sample of the emulated lab at ``t`` in one call: each platform as :func:`_emulate_side`
    (the chaser's, then the target's), the contact between them (:func:`emulate_contact`, into
    ``out``; ``contact`` false: none), and each sensor's reading, the hardware's dynamic wrench plus
    the contact's plus the bias, with ``noisy`` the noise ``sd`` and the quantisation ``resolution``
    (``noise``: per side the wrench's 6 standard normals and the encoders' 7 noises, scaled). Returns
    0, or the side (1 chaser, 2 target) whose forward kinematics failed."""
    if _emulate_side(Bc, t, servo_c, ext_c, acc_c, use_c, stc, geoc, cstc, noise, NOISE_ENCODER, counts_c):
        return 1
    if _emulate_side(Bt, t, servo_t, ext_t, acc_t, use_t, stt, geot, cstt, noise, NOISE_SIDE + NOISE_ENCODER, counts_t):
        return 2
    if contact:
        emulate_contact(t, stc, stt, k, prev, out)
    else:
        out[:] = 0.0
    for j in range(2):
        st, bias, F = (stc, bias_c, wrench_c) if j == 0 else (stt, bias_t, wrench_t)
        for i in range(6):
            x = st[U_F + i] + out[2 + 6 * j + i] + bias[i]
            if noisy:
                x = x + noise[NOISE_SIDE * j + NOISE_WRENCH + i] * sd[i]
                x = np.rint(x / resolution[i]) * resolution[i]
            F[i] = x
    return 0


# the emulated contact's constants: each sensor's placement in {P}, the tip (chaser's {S}), the face
# point, normal, half size (target's {S}), the law (0 linear, else the power law's exponent), k, c,
# friction, slip
K_RC, K_PC, K_RT, K_PT, K_TIP, K_FACE, K_N, K_HALF, K_LAW, K_K, K_C, K_MU, K_SLIP = (
    0, 9, 12, 21, 24, 27, 30, 33, 34, 35, 36, 37, 38)
K_SIZE = 39


@njit(cache=True)
def _pair_frames(stc, stt, k):
    """Both sensors' frames {S} in {L} from the plates' poses in ``stc``, ``stt`` and their
    placements in ``k``, the probe's tip, the face's point and its normal in {L}:
    ``(Rc, pc, Rt, pt, x, f, n)``."""
    RLc = stc[U_RL:U_RL + 9].reshape(3, 3)
    RLt = stt[U_RL:U_RL + 9].reshape(3, 3)
    Rc = mm(RLc, k[K_RC:K_RC + 9].reshape(3, 3))
    pc = mv(RLc, k[K_PC:K_PC + 3]) + stc[U_PL:U_PL + 3]
    Rt = mm(RLt, k[K_RT:K_RT + 9].reshape(3, 3))
    pt = mv(RLt, k[K_PT:K_PT + 3]) + stt[U_PL:U_PL + 3]
    x = mv(Rc, k[K_TIP:K_TIP + 3]) + pc
    f = mv(Rt, k[K_FACE:K_FACE + 3]) + pt
    n = mv(Rt, k[K_N:K_N + 3])
    return Rc, pc, Rt, pt, x, f, n


@njit(cache=True)
def normal_force(exponent, stiffness, damping, d, dd):
    """The contact law's normal force at penetration ``d`` and its rate ``dd``, zero out of contact
    and never pulling: linear ``k d + c d'`` (``exponent`` 0), else the power law
    ``d^n (k + c d')`` with ``n = exponent`` (Hunt-Crossley: 1.5)
    (:meth:`rss_pin.simulator.contact.ContactLaw.normal_force`)."""
    if d <= 0.0:
        return 0.0
    if exponent == 0.0:
        return max(0.0, stiffness * d + damping * dd)
    if exponent == 1.5:  # (the common case, without a pow)
        return max(0.0, d * math.sqrt(d) * (stiffness + damping * dd))
    return max(0.0, d ** exponent * (stiffness + damping * dd))


@njit(cache=True)
def emulate_contact(t, stc, stt, k, prev, out):
    """The emulated contact between the probe and the face at the plates' poses in ``stc``, ``stt``
    (:func:`emulate_unit`), the penetration's rate and the slip over the last sample from ``prev``
    (``[has, t, d, tip in the face's axes (3)]``, updated): ``out = [f_n, d, W_chaser (6), W_target
    (6)]``, each wrench on its hardware at its {S}, in {S} axes (equal and opposite at the tip)."""
    Rc, pc, Rt, pt, x, f, n = _pair_frames(stc, stt, k)
    nS = k[K_N:K_N + 3]
    d = np.dot(f - x, n)
    local = mv(Rt.T, x - f)
    dd = 0.0
    slip = np.zeros(3)
    if prev[0] > 0.5:
        dd = (d - prev[2]) / (t - prev[1])
        slip = (local - prev[3:6]) / (t - prev[1])
    prev[0], prev[1], prev[2] = 1.0, t, d
    prev[3:6] = local
    out[:] = 0.0
    out[1] = d
    ln = np.dot(local, nS)
    worst = 0.0
    for i in range(3):
        worst = max(worst, abs(local[i] - ln * nS[i]))
    if worst > k[K_HALF] or d <= 0.0:
        return
    fn = normal_force(k[K_LAW], k[K_K], k[K_C], d, dd)
    if fn <= 0.0:
        return
    F = fn * n
    mu = k[K_MU]
    if mu > 0.0:
        sn = np.dot(slip, nS)
        s_t = mv(Rt, slip - sn * nS)
        sl = math.sqrt(np.dot(s_t, s_t))
        if sl > 0.0:
            F = F - mu * fn * s_t / max(sl, k[K_SLIP])
    out[0] = fn
    fS = mv(Rc.T, F)
    out[2:5] = fS
    out[5:8] = cross3(mv(Rc.T, x - pc), fS)
    fS = -mv(Rt.T, F)
    out[8:11] = fS
    out[11:14] = cross3(mv(Rt.T, x - pt), fS)


@njit(cache=True)
def sense_unit(q, st, geo, cst, F_S, v, a, bias, com_S, R_B, out):
    """The loop's reading of one side: the plate's pose from the joint feedback ``q`` (forward
    kinematics warm-started from ``st``, into ``st`` as :func:`emulate_unit`), the external wrench
    ``F_ext = F_S - F_dyn - bias`` in {S} with the hardware's dynamic wrench at that orientation and
    the body motion ``v``, ``a`` (:class:`~rss_pin.zerog.payload.FastCompensator`; ``cst`` holds the
    compensator's parameters), and that wrench moved to the spacecraft's centre of mass ``com_S``,
    in {L} axes by the spacecraft's orientation ``R_B``: ``out = [F_ext (6), W (6)]``; with room
    for them, the legs' forces (:func:`leg_forces_unit`) after. Returns the forward kinematics'
    status."""
    status, pw, Rw = _place_unit(q, st, geo, cst)
    if status:
        return status
    st[U_PW:U_PW + 3] = pw
    st[U_RW:U_RW + 9] = Rw.ravel()
    Fd = _moving_wrench(cst, Rw, v, a)
    for i in range(6):
        out[i] = F_S[i] + Fd[i] - bias[i]
    f = out[0:3]
    tau = out[3:6] - cross3(com_S, f)
    out[6:9] = mv(R_B, f)
    out[9:12] = mv(R_B, tau)
    if out.shape[0] >= 18:
        F = np.empty(6)
        for i in range(6):
            F[i] = F_S[i] - bias[i]
        leg_forces_unit(st, geo, cst, Rw, v, a, F, out[12:18])
    return 0


@njit(cache=True)
def leg_forces_unit(st, geo, cst, Rw, v, a, F_S, out):
    """Each leg's axial force (positive in compression) into ``out``, at the plate's pose in ``st``
    (in {C}; :func:`_place_unit`) and in {0} (``Rw``), its body motion ``v``, ``a`` and the
    sensor's reading ``F_S`` (tare removed): the plate's Newton-Euler equations give the legs'
    wrench ``RNEA_P(v, a, g) - X_SP^T F_S`` (:mod:`rss_pin.platform.loads`), and the transpose of
    the inverse Jacobian maps the forces to it. A singular pose gives NaN."""
    X = cst[C_XSP:C_XSP + 36].reshape(6, 6)
    Wp = body_wrench(cst[C_PLATE:C_PLATE + 10], Rw, v, a, cst[C_G:C_G + 3]) - mv(X.T, F_S)
    R = st[U_R:U_R + 9].reshape(3, 3)
    W = np.empty(6)
    W[0:3] = mv(R, Wp[0:3])
    W[3:6] = mv(R, Wp[3:6])
    (axis_local, axis, Mrot, Mtrans, base, top, nu, ns, lmin, lmax, neutral_p, neutral_R, vleg,
     sc) = _unpack(geo)
    J = inverse_jacobian(st[U_P:U_P + 3], R, base, top)[0]
    f, det = solve6(J.T.copy(), W)
    if det == 0.0:
        out[:] = np.nan
        return
    out[:] = f


@njit(cache=True)
def sense_side(counts, F_S, t, dt, st, geo, cst, B, bias, com_S, R_B, out):
    """:func:`sense_unit` of one side from its encoder ``counts`` (the positions by the constants'
    zero offsets and counts per unit) at the commanded motion of time ``t`` (:func:`cmd_motion` of
    the history ``B``, loop tick ``dt``)."""
    q = from_counts(counts, cst[C_ZERO:C_ZERO + 7], cst[C_CPU:C_CPU + 7])
    m = np.empty(12)
    cmd_motion(B, t, dt, m)
    return sense_unit(q, st, geo, cst, F_S, m[0:6], m[6:12], bias, com_S, R_B, out)


@njit(cache=True)
def measure_pair(stc, stt, Fc, Ft, k, out):
    """The contact as the loop sees it at the reached poses of ``stc``, ``stt`` (:func:`sense_unit`),
    nominal geometry (``k`` as :func:`emulate_contact`'s, the tip with any offset): ``out = [d,
    f_m, n_L (3)]``, the penetration, the sensed normal force (the mean of both sensors'
    compensated forces along the face normal) and that normal in {L}."""
    Rc, pc, Rt, pt, x, f, n = _pair_frames(stc, stt, k)
    out[0] = np.dot(f - x, n)
    out[1] = 0.5 * (np.dot(mv(Rc, Fc[:3]), n) - np.dot(mv(Rt, Ft[:3]), n))
    out[2:5] = n


@njit(cache=True)
def sense_pair(cc, Fc, ct, Ft, t, dt, stc, geoc, cstc, Bc, biasc, comc, RBc, outc, stt, geot, cstt, Bt, biast, comt,
               RBt, outt, k, m):
    """Both sides' :func:`sense_side` (chaser ``*c``, target ``*t``) and then :func:`measure_pair`
    into ``m``, in one call. Returns 0, or 1 (2) if the chaser's (target's) forward kinematics
    failed."""
    if sense_side(cc, Fc, t, dt, stc, geoc, cstc, Bc, biasc, comc, RBc, outc):
        return 1
    if sense_side(ct, Ft, t, dt, stt, geot, cstt, Bt, biast, comt, RBt, outt):
        return 2
    measure_pair(stc, stt, outc[0:6], outt[0:6], k, m)
    return 0


@njit(cache=True)
def sense_log_pair(cc, Fc, ct, Ft, loc, hic, lot, hit, t, dt, stc, geoc, cstc, Bc, biasc, comc, RBc, outc, stt, geot,
                   cstt, Bt, biast, comt, RBt, outt, k, m, row, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb,
                   at_energy):
    """The simulator loop's sense in one call: both samples screened (:func:`sample_ok`, the counts
    within ``[lo*, hi*]``), then :func:`sense_pair` and :func:`log_pair`. Returns -1 (nothing
    done) if a sample is not fit to use, else :func:`sense_pair`'s 0, 1 or 2."""
    if not (sample_ok(Fc, cc, loc, hic) and sample_ok(Ft, ct, lot, hit)):
        return -1
    failed = sense_pair(cc, Fc, ct, Ft, t, dt, stc, geoc, cstc, Bc, biasc, comc, RBc, outc, stt, geot, cstt, Bt,
                        biast, comt, RBt, outt, k, m)
    if failed:
        return failed
    log_pair(row, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, at_energy)
    return 0


@njit(cache=True)
def pair_state(tip, face, normal, half, ca, Ra, va, La, Iia, cb, Rb, vb, Lb, Iib):
    """:func:`pair_kinematics` of two bodies given by their angular momentum and inverse body
    inertia instead of their angular velocity."""
    return pair_kinematics(tip, face, normal, half, ca, Ra, va, mv(Ra, mv(Iia, mv(Ra.T, La))), cb, Rb, vb,
                           mv(Rb, mv(Iib, mv(Rb.T, Lb))))


@njit(cache=True)
def pair_kinematics(tip, face, normal, half, ca, Ra, va, wa, cb, Rb, vb, wb):
    """The contact's kinematics (:func:`rss_pin.simulator.contact.contact_state`) of two bodies
    given by their centre of mass, orientation, velocity and angular velocity in {L}: ``(d, dd, x,
    n, slip, inside, U_a, U_b)``, with ``U_a``, ``U_b`` the wrenches of a unit normal force at the
    tip on each (about its centre of mass, {L} axes)."""
    rx = mv(Ra, tip)
    x = ca + rx
    f = cb + mv(Rb, face)
    n = mv(Rb, normal)
    d = np.dot(f - x, n)
    vx = va + cross3(wa, rx)
    vf = vb + cross3(wb, x - cb)
    rel = vf - vx
    dd = np.dot(rel, n)
    slip = -(rel - dd * n)
    inside = True
    if half > 0.0:
        off = x - f - np.dot(x - f, n) * n
        inside = np.abs(mv(Rb.T, off)).max() <= half
    Ua = np.empty(6)
    Ub = np.empty(6)
    Ua[:3] = n
    Ua[3:] = cross3(rx, n)
    Ub[:3] = -n
    Ub[3:] = -cross3(x - cb, n)
    return d, dd, x, n, slip, inside, Ua, Ub


@njit(cache=True)
def plate_twist(R_B, c_B, R_0L, p_0L, R_BP, p_BP, pw, Rw, dt):
    """The plate twist ``[v; w]`` (of {P}'s origin, in {0}) that carries the plate from ``(pw, Rw)``
    in ``dt`` to where it carries a spacecraft whose body frame is ``(R_B, c_B)`` in {L}: to
    ``T_0L (R_B, c_B) T_BP``."""
    out = np.empty(6)
    plate_twist_into(R_B, c_B, R_0L, p_0L, R_BP, p_BP, pw, Rw, dt, out)
    return out


@njit(cache=True)
def plate_twist_into(R_B, c_B, R_0L, p_0L, R_BP, p_BP, pw, Rw, dt, out):
    """:func:`plate_twist` into ``out`` (the loop's own array: no new one to hand back each tick)."""
    R = mm(R_0L, mm(R_B, R_BP))
    p = mv(R_0L, mv(R_B, p_BP) + c_B) + p_0L
    out[:3] = (p - pw) / dt
    out[3:] = log3(mm(R, Rw.T)) / dt


@njit(cache=True)
def body_energy(mass, v, R, Iinv, L):
    """Kinetic energy of a rigid body: ``m v.v / 2 + w.L / 2``, ``w = R I^-1 R^T L``."""
    w = mv(R, mv(Iinv, mv(R.T, L)))
    return 0.5 * mass * np.dot(v, v) + 0.5 * np.dot(w, L)


@njit(cache=True)
def sample_ok(w, fb, lo, hi):
    """Whether a side's sample is fit to use: its wrench ``w`` finite, its encoder counts ``fb``
    finite and within ``[lo, hi]``."""
    for i in range(w.shape[0]):
        if not math.isfinite(w[i]):
            return False
    for i in range(fb.shape[0]):
        x = fb[i]
        if not (x >= lo[i] and x <= hi[i]):  # (False for NaN)
            return False
    return True


@njit(cache=True)
def first_outside(x, lo, hi, tol):
    """The first index where ``x`` is not within ``[lo - tol, hi + tol]`` (NaN is not), or -1."""
    for i in range(x.shape[0]):
        if not (x[i] >= lo[i] - tol and x[i] <= hi[i] + tol):
            return i
    return -1


@njit(cache=True)
def gate_counts(x, lo, hi, tol, zero, per_unit, counts):
    """:func:`first_outside` of the command ``x`` and, when it is within, its encoder counts
    (:func:`to_counts`) into ``counts``: the first index outside, or -1."""
    k = first_outside(x, lo, hi, tol)
    if k < 0:
        _counts_into(x, zero, per_unit, counts)
    return k


@njit(cache=True)
def side_command(X, B, t, lo, hi, tol, cst, counts, row, at):
    """A side's tick out of the simulator loop, in one call: the controller's payload pose (its
    context array ``X``) into the commanded history ``B`` (:func:`cmd_push`, for ``t``), its joints
    ``[aux, l1..l6]`` through :func:`gate_counts` (their encoder counts, by the side's constants
    ``cst``, into ``counts``) and into the log's ``row[at:at + 7]``. Returns ``(the first index
    outside the limits or -1, whether B is now full)``."""
    full = cmd_push(B, t, X[X_RW:X_RW + 9].reshape(3, 3), X[X_PW:X_PW + 3])
    q = X[X_Q:X_Q + 7]
    k = gate_counts(q, lo, hi, tol, cst[C_ZERO:C_ZERO + 7], cst[C_CPU:C_CPU + 7], counts)
    for i in range(7):
        row[at + i] = q[i]
    return k, full


@njit(cache=True)
def quaternion_wxyz(R, out):
    """The unit quaternion ``[w, x, y, z]`` of the rotation ``R`` into ``out``, ``w >= 0``
    (Shepperd's method: the largest of the four squares first, for accuracy)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        r = math.sqrt(1.0 + tr)
        h = 0.5 / r
        w, x, y, z = 0.5 * r, (R[2, 1] - R[1, 2]) * h, (R[0, 2] - R[2, 0]) * h, (R[1, 0] - R[0, 1]) * h
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        r = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        h = 0.5 / r
        w, x, y, z = (R[2, 1] - R[1, 2]) * h, 0.5 * r, (R[0, 1] + R[1, 0]) * h, (R[0, 2] + R[2, 0]) * h
    elif R[1, 1] >= R[2, 2]:
        r = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        h = 0.5 / r
        w, x, y, z = (R[0, 2] - R[2, 0]) * h, (R[0, 1] + R[1, 0]) * h, 0.5 * r, (R[1, 2] + R[2, 1]) * h
    else:
        r = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        h = 0.5 / r
        w, x, y, z = (R[1, 0] - R[0, 1]) * h, (R[0, 2] + R[2, 0]) * h, (R[1, 2] + R[2, 1]) * h, 0.5 * r
    sign = -1.0 if w < 0.0 else 1.0
    out[0], out[1], out[2], out[3] = sign * w, sign * x, sign * y, sign * z


@njit(cache=True)
def log_attitudes(row, at, Ra, La, Iia, Rb, Lb, Iib):
    """Both spacecraft's attitude and angular velocity into a log row from ``at``: for each (chaser,
    then target) the quaternion ``[w, x, y, z]`` of ``R`` and ``w = R I^-1 R^T L`` in {L}."""
    q = np.empty(4)
    for j in range(2):
        R, L, Iinv = (Ra, La, Iia) if j == 0 else (Rb, Lb, Iib)
        quaternion_wxyz(R, q)
        k = at + 7 * j
        for i in range(4):
            row[k + i] = q[i]
        row[k + 4], row[k + 5], row[k + 6] = _omega3(R, Iinv, L[0], L[1], L[2])


@njit(cache=True)
def log_pair(row, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, at_energy):
    """Both spacecraft into a log row: ``row[1:13]`` the centres of mass and velocities (chaser,
    then target), ``row[at_energy]`` their kinetic energy (:func:`body_energy`)."""
    for i in range(3):
        row[1 + i] = ca[i]
        row[4 + i] = va[i]
        row[7 + i] = cb[i]
        row[10 + i] = vb[i]
    row[at_energy] = body_energy(ma, va, Ra, Iia, La) + body_energy(mb, vb, Rb, Iib, Lb)


@njit(cache=True)
def motion_ok(q, q_prev, v_prev, dt, vlim, alim, lo, hi):
    """Whether the target ``q`` after ``q_prev`` (its rate ``v_prev``) keeps every axis within its
    speed ``vlim``, acceleration ``alim`` and positions ``[lo, hi]`` (``False`` for NaN): the lab
    runtime's command gate, as ``v = (q - q_prev) / dt``, ``a = (v - v_prev) / dt``."""
    for i in range(q.shape[0]):
        v = (q[i] - q_prev[i]) / dt
        a = (v - v_prev[i]) / dt
        if not (abs(v) <= vlim[i] and abs(a) <= alim[i] and q[i] >= lo[i] and q[i] <= hi[i]):
            return False
    return True


@njit(cache=True)
def following_error(q, want, limit):
    """``(max |q - want|, the first index where it is beyond limit or -1)``."""
    worst = 0.0
    k = -1
    for i in range(q.shape[0]):
        e = abs(q[i] - want[i])
        if e > worst:
            worst = e
        if k < 0 and e > limit[i]:
            k = i
    return worst, k


@njit(cache=True)
def stream_accept(q, due, dt, sq, sv, sa, zero, per_unit, counts, ht, hq, ring):
    """A command ``q`` taken into its platform's commanded stream: ``v = (q - sq) / dt`` and ``a =
    (v - sv) / dt``, then the stream's position, rate and acceleration ``sq, sv, sa`` (in place),
    its encoder counts into ``counts`` (:func:`to_counts`), and ``(due, q)`` into the ring of the
    last commands ``ht, hq`` (``ring = [how many, where the next goes]``)."""
    for i in range(q.shape[0]):
        v = (q[i] - sq[i]) / dt
        sa[i] = (v - sv[i]) / dt
        sv[i] = v
        sq[i] = q[i]
    _counts_into(q, zero, per_unit, counts)
    n = ht.shape[0]
    j = ring[1]
    ht[j] = due
    hq[j, :] = q
    ring[1] = (j + 1) % n
    ring[0] = min(ring[0] + 1, n)


@njit(cache=True)
def stream_at(t, ht, hq, ring, out):
    """The commanded stream of :func:`stream_accept`'s ring at ``t`` (linear between commands,
    the newest after it) into ``out``; ``False`` (``out`` untouched) before its oldest command."""
    n, N = ring[0], ht.shape[0]
    first = (ring[1] - n) % N
    if n == 0 or t < ht[first]:
        return False
    for k in range(n - 1, -1, -1):
        j = (first + k) % N
        if ht[j] <= t:
            if k == n - 1:
                out[:] = hq[j]
            else:
                j1 = (j + 1) % N
                dt_, span = t - ht[j], ht[j1] - ht[j]
                for i in range(out.shape[0]):
                    out[i] = hq[j, i] + (hq[j1, i] - hq[j, i]) * dt_ / span
            return True
    return False


@njit(cache=True)
def stream_error(t, ht, hq, ring, q, limit, want):
    """Feedback ``q``'s following error against the commanded stream at ``t`` (:func:`stream_at`,
    into ``want``): ``(found, max |q - want|, the first index beyond limit or -1)``."""
    if not stream_at(t, ht, hq, ring, want):
        return False, 0.0, -1
    worst, k = following_error(q, want, limit)
    return True, worst, k


@njit(cache=True)
def first_at_range(w, tol):
    """The first index where ``|w|`` is not below ``tol`` (NaN is not), or -1."""
    for i in range(w.shape[0]):
        if not abs(w[i]) < tol[i]:
            return i
    return -1


@njit(cache=True)
def ls_accumulate(A, y, d, dd, f):
    """``A += phi phi^T``, ``y += phi f`` for ``phi = [d, dd, 1]`` (in place)."""
    phi = np.empty(3)
    phi[0], phi[1], phi[2] = d, dd, 1.0
    for i in range(3):
        y[i] += phi[i] * f
        for j in range(3):
            A[i, j] += phi[i] * phi[j]


@njit(cache=True)
def sym_lstsq(A, y, rcond):
    """``numpy.linalg.lstsq(A, y, rcond)`` for a symmetric ``A``: the minimum-norm least-squares
    solution, through the eigen-decomposition (the singular values are the eigenvalues' moduli),
    eigenvalues below ``rcond`` times the largest dropped."""
    lam, V = np.linalg.eigh(A)
    top = np.abs(lam).max()
    x = np.zeros(A.shape[0])
    for k in range(lam.shape[0]):
        if abs(lam[k]) > rcond * top and lam[k] != 0.0:
            c = np.dot(V[:, k], y) / lam[k]
            for i in range(x.shape[0]):
                x[i] += c * V[i, k]
    return x


@njit(cache=True)
def _counts_into(q, zero, per_unit, out):
    """Encoder counts (int64) of positions ``q`` into ``out``: ``rint(zero + per_unit q)``."""
    for i in range(q.shape[0]):
        out[i] = np.int64(np.rint(zero[i] + per_unit[i] * q[i]))


@njit(cache=True)
def to_counts(q, zero, per_unit):
    """Encoder counts (int64) of positions ``q``: ``rint(zero + per_unit q)``."""
    out = np.empty(q.shape[0], np.int64)
    _counts_into(q, zero, per_unit, out)
    return out


@njit(cache=True)
def from_counts(c, zero, per_unit):
    """Positions of encoder counts ``c``: ``(c - zero) / per_unit``."""
    out = np.empty(c.shape[0])
    for i in range(c.shape[0]):
        out[i] = (c[i] - zero[i]) / per_unit[i]
    return out


# --- the allocation QP's feasibility ---------------------------------------------------------------


@njit(cache=True)
def qp_feasible(A, lb, ub, C, yl, yu, hard, tol):
    """Whether the allocation QP (:mod:`rss_pin.solvers.qp`) has a point within ``tol`` of every
    constraint. Its legs' rates are fixed by the equality, ``l' = -A[:6, 0] a' - A[:6, 7] s``, so the
    feasible set is a polygon in ``(a', s)``: the aux and ``s`` boxes, each leg's rate bounds, the yaw
    row, and (hard) ``a' = rate s``. Bounded by the boxes, it is empty exactly when none of the
    pairwise intersections of its edges' lines satisfies every row: about 200 candidate points
    checked against 20 rows, a few microseconds -- against the thousands of iterations an
    interior method spends before it gives up on an empty set."""
    n = 6
    m = 2 + 2 * n + 2 + 2 + (2 if hard else 0)
    G = np.empty((m, 2))  # rows G [a', s] <= h
    h = np.empty(m)
    k = 0
    G[k, 0], G[k, 1], h[k] = 1.0, 0.0, ub[0]
    G[k + 1, 0], G[k + 1, 1], h[k + 1] = -1.0, 0.0, -lb[0]
    k += 2
    for i in range(n):
        a0, a7 = -A[i, 0], -A[i, 7]  # l'_i = a0 a' + a7 s
        G[k, 0], G[k, 1], h[k] = a0, a7, ub[1 + i]
        G[k + 1, 0], G[k + 1, 1], h[k + 1] = -a0, -a7, -lb[1 + i]
        k += 2
    G[k, 0], G[k, 1], h[k] = 0.0, 1.0, ub[7]
    G[k + 1, 0], G[k + 1, 1], h[k + 1] = 0.0, -1.0, -lb[7]
    k += 2
    G[k, 0], G[k, 1], h[k] = C[0, 0], C[0, 7], yu
    G[k + 1, 0], G[k + 1, 1], h[k + 1] = -C[0, 0], -C[0, 7], -yl
    k += 2
    if hard:  # a' - rate s = 0 (A[6, 0] = 1, A[6, 7] = -rate)
        G[k, 0], G[k, 1], h[k] = A[6, 0], A[6, 7], 0.0
        G[k + 1, 0], G[k + 1, 1], h[k + 1] = -A[6, 0], -A[6, 7], 0.0
    # (a', s) = (0, 0), holding still, is feasible whenever every bound admits zero rates -- always
    # without acceleration limits: then the one point decides, not the ~200 intersections
    zero = True
    for r in range(m):
        if 0.0 > h[r] + tol * (1.0 + abs(h[r])):
            zero = False
            break
    if zero:
        return True
    for i in range(m):
        for j in range(i + 1, m):
            det = G[i, 0] * G[j, 1] - G[i, 1] * G[j, 0]
            if abs(det) < 1e-300:
                continue
            x0 = (h[i] * G[j, 1] - G[i, 1] * h[j]) / det
            x1 = (G[i, 0] * h[j] - h[i] * G[j, 0]) / det
            ok = True
            for r in range(m):
                if G[r, 0] * x0 + G[r, 1] * x1 > h[r] + tol * (1.0 + abs(h[r])):
                    ok = False
                    break
            if ok:
                return True
    return False


MET_TOL = 1e-12  # m/s, rad/s: how far the closed form's rounding may pass a bound (proxsuite's own: 1e-10)


@njit(cache=True)
def qp_met(H, g, A, lb, ub, C, yl, yu, hard, x, y, z):
    """The allocation QP (:mod:`rss_pin.solvers.qp`) solved in closed form when its solution meets
    the command, ``s = 1``: the problem is then one-dimensional along the redundancy, a parabola
    in the aux rate clamped to the interval that its box, the legs' bounds and the yaw row leave at
    ``s = 1`` (a hard problem has no freedom left: ``a' = rate``). ``True`` when the
    Karush-Kuhn-Tucker conditions of the whole QP hold there -- the point within every bound (to
    ``MET_TOL``), the multiplier of ``s <= 1`` and that of the bound that clamps ``a'`` of the
    right sign -- which for this strictly convex problem make it the one optimum: then ``x`` is the
    solution and ``y``, ``z`` its multipliers in proxsuite's convention (``H x + g + A^T y + C^T
    z[:1] + z[1:] = 0``, a multiplier positive at an upper bound), the certificate the tests check.
    ``False`` when the command cannot be met, or the optimum shrinks it (or two bounds meet where
    the clamp lies, and the one it names does not certify the point): the iterative solver's case
    (``x``, ``y``, ``z`` then not to be read)."""
    if lb[7] > 1.0 or ub[7] < 1.0:
        return False
    Ha, Hl, Hs, g0, gs = H[0, 0], H[1, 1], H[7, 7], g[0], g[7]
    c0, c7 = C[0, 0], C[0, 7]
    # at s = 1 the legs' rates are l = v - w a', with v = -A[:6, 7] and w = A[:6, 0]
    row, side = -1, 0.0  # the bound that clamps a': 0 the aux box, 1 + i leg i, 7 the yaw row; side +1 above
    if hard:
        rate = -A[6, 7]
        a = rate
    else:
        ww, wv = 0.0, 0.0
        for i in range(6):
            ww += A[i, 0] * A[i, 0]
            wv -= A[i, 0] * A[i, 7]
        best = (Hl * wv - g0) / (Ha + Hl * ww)  # the minimiser of Ha a^2 / 2 + g0 a + Hl |v - w a|^2 / 2
        lo, hi, row_lo, row_hi = lb[0], ub[0], 0, 0
        for i in range(6):
            w, v = A[i, 0], -A[i, 7]
            if w > 0.0:
                a_lo, a_hi = (v - ub[1 + i]) / w, (v - lb[1 + i]) / w
            elif w < 0.0:
                a_lo, a_hi = (v - lb[1 + i]) / w, (v - ub[1 + i]) / w
            else:
                continue  # the leg's rate is v whatever a' is: checked below
            if a_lo > lo:
                lo, row_lo = a_lo, 1 + i
            if a_hi < hi:
                hi, row_hi = a_hi, 1 + i
        if c0 != 0.0:
            a_lo, a_hi = (yl - c7) / c0, (yu - c7) / c0
            if c0 < 0.0:
                a_lo, a_hi = a_hi, a_lo
            if a_lo > lo:
                lo, row_lo = a_lo, 7
            if a_hi < hi:
                hi, row_hi = a_hi, 7
        if lo > hi:
            return False
        a = best
        if best > hi:
            a, row, side = hi, row_hi, 1.0
        elif best < lo:
            a, row, side = lo, row_lo, -1.0
    # within every bound (the clamp's rounding allowed MET_TOL)
    if a < lb[0] - MET_TOL or a > ub[0] + MET_TOL:
        return False
    yaw = c0 * a + c7
    if yaw < yl - MET_TOL or yaw > yu + MET_TOL:
        return False
    x[0] = a
    x[7] = 1.0
    df_a = Ha * a + g0  # the cost's slopes at (a', 1)
    df_s = Hs + gs
    for i in range(6):
        li = -A[i, 7] - A[i, 0] * a
        if li < lb[1 + i] - MET_TOL or li > ub[1 + i] + MET_TOL:
            return False
        x[1 + i] = li
        y[i] = -Hl * li  # a leg off its bounds: its row's multiplier from the slope in l_i
        df_a -= Hl * li * A[i, 0]  # d l_i / d a' = -w_i
        df_s -= Hl * li * A[i, 7]  # d l_i / d s = v_i
    for k in range(9):
        z[k] = 0.0
    if hard:  # a' = rate s, its row's multiplier from the slope in a'
        y[6] = -df_a
        z[8] = -df_s - df_a * rate
        return z[8] >= 0.0
    if row == 0:  # the aux box, above (side > 0) or below
        z[1] = -df_a
        ok = z[1] * side >= 0.0
        z[8] = -df_s
    elif row > 0 and row <= 6:  # leg i's bound: its box multiplier k, from the slope in a'
        i = row - 1
        k = df_a / A[i, 0]
        y[i] -= k
        z[1 + row] = k
        ok = k * (1.0 if side * A[i, 0] < 0.0 else -1.0) >= 0.0  # above when side w < 0
        z[8] = k * A[i, 7] - df_s
    elif row == 7:  # the yaw row, above when side c0 > 0
        z[0] = -df_a / c0
        ok = z[0] * (1.0 if side * c0 > 0.0 else -1.0) >= 0.0
        z[8] = -df_s - c7 * z[0]
    else:  # a' within its interval: only s <= 1 is active
        ok = True
        z[8] = -df_s
    return ok and z[8] >= 0.0
