#include "platform.hpp"

#include <algorithm>

namespace rss {

void leg_vectors(const double* p, const double* R, const double* base, const double* top, double* d) {
    for (int i = 0; i < 6; ++i)
        for (int r = 0; r < 3; ++r) {
            double rb = R[3 * r] * top[3 * i] + R[3 * r + 1] * top[3 * i + 1] + R[3 * r + 2] * top[3 * i + 2];
            d[3 * i + r] = p[r] + rb - base[3 * i + r];
        }
}

void lengths(const double* p, const double* R, const double* base, const double* top, double* out) {
    double d[18];
    leg_vectors(p, R, base, top, d);
    for (int i = 0; i < 6; ++i)
        out[i] = std::sqrt(d[3 * i] * d[3 * i] + d[3 * i + 1] * d[3 * i + 1] + d[3 * i + 2] * d[3 * i + 2]);
}

double plate_yaw(const double* R, const double* neutral_R) {
    double Rr[9];
    mmt3(R, neutral_R, Rr);
    return std::atan2(Rr[3], Rr[0]);
}

Violation worst_violation(const double* p, const double* R, const double* base, const double* top, const double* nu,
                          const double* ns, const double* lmin, const double* lmax, double cone_u, double cone_s,
                          double yaw_limit, const double* neutral_R) {
    double d[18];
    leg_vectors(p, R, base, top, d);
    double yaw = plate_yaw(R, neutral_R);
    Violation v{std::fabs(yaw) - yaw_limit, 4, -1, yaw};
    for (int i = 0; i < 6; ++i) {
        const double* di = d + 3 * i;
        double li = std::sqrt(di[0] * di[0] + di[1] * di[1] + di[2] * di[2]);
        double cu = (di[0] * nu[3 * i] + di[1] * nu[3 * i + 1] + di[2] * nu[3 * i + 2]) / li;
        double cs = 0.0;  // spherical: (R^T d) . ns
        for (int r = 0; r < 3; ++r)
            cs += di[r] * (R[3 * r] * ns[3 * i] + R[3 * r + 1] * ns[3 * i + 1] + R[3 * r + 2] * ns[3 * i + 2]);
        cs /= li;
        double au = std::acos(std::max(-1.0, std::min(1.0, cu)));
        double as = std::acos(std::max(-1.0, std::min(1.0, cs)));
        const double ex[4] = {lmin[i] - li, li - lmax[i], au - cone_u, as - cone_s};
        const double val[4] = {li, li, au, as};
        for (int k = 0; k < 4; ++k)
            if (ex[k] > v.excess) v = Violation{ex[k], k, i, val[k]};
    }
    return v;
}

void inverse_jacobian(const double* p, const double* R, const double* base, const double* top, double* J, double* L) {
    for (int i = 0; i < 6; ++i) {
        const double* t = top + 3 * i;
        double rb0 = R[0] * t[0] + R[1] * t[1] + R[2] * t[2];
        double rb1 = R[3] * t[0] + R[4] * t[1] + R[5] * t[2];
        double rb2 = R[6] * t[0] + R[7] * t[1] + R[8] * t[2];
        double d0 = p[0] + rb0 - base[3 * i], d1 = p[1] + rb1 - base[3 * i + 1], d2 = p[2] + rb2 - base[3 * i + 2];
        double li = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        double n0 = d0 / li, n1 = d1 / li, n2 = d2 / li;
        L[i] = li;
        double* row = J + 6 * i;
        row[0] = n0;
        row[1] = n1;
        row[2] = n2;
        row[3] = rb1 * n2 - rb2 * n1;
        row[4] = rb2 * n0 - rb0 * n2;
        row[5] = rb0 * n1 - rb1 * n0;
    }
}

int fk_newton(const double* target, const double* p0, const double* R0, const double* base, const double* top,
              double tol, int max_iter, double* p, double* R, int* iterations, double* residual) {
    for (int k = 0; k < 3; ++k) p[k] = p0[k];
    for (int k = 0; k < 9; ++k) R[k] = R0[k];
    double err = INF;
    double J[36], L[6], r[6], delta[6];
    for (int it = 0; it <= max_iter; ++it) {
        inverse_jacobian(p, R, base, top, J, L);
        err = 0.0;
        bool nan = false;
        for (int i = 0; i < 6; ++i) {
            r[i] = target[i] - L[i];
            double a = std::fabs(r[i]);
            if (a != a) nan = true;
            if (a > err) err = a;
        }
        if (nan) err = NAN;  // (numpy's max propagates NaN)
        if (err < tol) {
            *iterations = it;
            *residual = err;
            return 0;
        }
        if (it == max_iter || !finite(err)) break;
        double det = solve6(J, r, delta);
        if (std::fabs(det) < 1e-12) {
            *iterations = it;
            *residual = err;
            return 2;
        }
        for (int k = 0; k < 3; ++k) p[k] = p[k] + delta[k];
        exp_so3_left(delta[3], delta[4], delta[5], R, R);
    }
    *iterations = max_iter;
    *residual = err;
    return 3;
}

namespace {

// fold root r of constraint k into the running bounds (a root at 0 decided by the slope)
inline void bound(double r, double slope, int k, Interval& b) {
    if (!finite(r)) return;
    if (r > 0.0 || (r == 0.0 && slope < 0.0)) {
        if (r < b.hi) {
            b.hi = r;
            b.khi = k;
        }
    } else if (r < 0.0 || slope > 0.0) {
        if (r > b.lo) {
            b.lo = r;
            b.klo = k;
        }
    }
}

// fold the real roots of A s^2 + B s + C (stable form) into the bounds
inline void quad(double A, double B, double C, int k, Interval& b) {
    double disc = B * B - 4.0 * A * C;
    if (disc < 0.0) return;
    double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
    if (A != 0.0) bound(q / A, B, k, b);
    if (q != 0.0) bound(C / q, B, k, b);
}

constexpr Interval INFEASIBLE{0.0, -1, 0.0, -1, 1};

inline double wrap(double a) { return pymod(a + PI, 2.0 * PI) - PI; }

// largest real root of m^3 + a2 m^2 + a1 m + a0 (Cardano / trigonometric form), polished
double cubic_largest_root(double a2, double a1, double a0) {
    double P = a1 - a2 * a2 / 3.0;
    double Q = 2.0 * std::pow(a2, 3) / 27.0 - a2 * a1 / 3.0 + a0;
    double disc = 0.25 * Q * Q + std::pow(P, 3) / 27.0;
    double t;
    if (disc > 0.0) {
        double sq = std::sqrt(disc);
        double u = -0.5 * Q + sq, v = -0.5 * Q - sq;
        t = std::copysign(std::pow(std::fabs(u), 1.0 / 3.0), u) + std::copysign(std::pow(std::fabs(v), 1.0 / 3.0), v);
    } else if (P < 0.0) {
        double r = std::sqrt(-P / 3.0);
        double arg = std::max(-1.0, std::min(1.0, -0.5 * Q / std::pow(r, 3)));
        t = 2.0 * r * std::cos(std::acos(arg) / 3.0);
    } else {
        t = 0.0;
    }
    double m = t - a2 / 3.0;
    for (int k = 0; k < 2; ++k) {
        double f = ((m + a2) * m + a1) * m + a0;
        double df = (3.0 * m + 2.0 * a2) * m + a1;
        if (df != 0.0) m -= f / df;
    }
    return m;
}

}  // namespace

Interval x_interval(const double* p, const double* R, const double* base, const double* top, const double* e,
                    const double* nu, const double* ns, const double* lmin, const double* lmax, double cu, double cs) {
    double d[18];
    leg_vectors(p, R, base, top, d);
    double cu2 = cu * cu, cs2 = cs * cs;
    Interval b{-INF, -1, INF, -1, 0};
    for (int i = 0; i < 6; ++i) {
        const double* di = d + 3 * i;
        const double* nsi = ns + 3 * i;
        const double* nui = nu + 3 * i;
        double de = di[0] * e[0] + di[1] * e[1] + di[2] * e[2];
        double dd = di[0] * di[0] + di[1] * di[1] + di[2] * di[2];
        double m0 = R[0] * nsi[0] + R[1] * nsi[1] + R[2] * nsi[2];
        double m1 = R[3] * nsi[0] + R[4] * nsi[1] + R[5] * nsi[2];
        double m2 = R[6] * nsi[0] + R[7] * nsi[1] + R[8] * nsi[2];
        double dnu = di[0] * nui[0] + di[1] * nui[1] + di[2] * nui[2];
        double dns = di[0] * m0 + di[1] * m1 + di[2] * m2;
        double enu = nui[0] * e[0] + nui[1] * e[1] + nui[2] * e[2];
        double ens = m0 * e[0] + m1 * e[1] + m2 * e[2];
        double Cmax = lmax[i] * lmax[i] - dd;
        double Cmin = dd - lmin[i] * lmin[i];
        double Cu = dnu * dnu - cu2 * dd;
        double Cs = dns * dns - cs2 * dd;
        if (Cmax < 0.0 || Cmin < 0.0 || Cu < 0.0 || Cs < 0.0 || dnu <= 0.0 || dns <= 0.0) return INFEASIBLE;
        quad(-1.0, -2.0 * de, Cmax, i, b);
        quad(1.0, 2.0 * de, Cmin, 6 + i, b);
        quad(enu * enu - cu2, 2.0 * (dnu * enu - cu2 * de), Cu, 12 + i, b);
        quad(ens * ens - cs2, 2.0 * (dns * ens - cs2 * de), Cs, 18 + i, b);
    }
    return b;
}

int quartic_real_roots(double c4, double c3, double c2, double c1, double c0, double* out) {
    // depressed form y^4 + p y^2 + q y + r with x = y - B/4; for q != 0 the resolvent
    // m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0 has a root m > 0 and the quartic splits into
    // y^2 -+ s y + (p/2 + m +- q/(2 s)) with s = sqrt(2 m)
    int n = 0;
    double B = c3 / c4, C = c2 / c4, D = c1 / c4, E = c0 / c4;
    double p = C - 3.0 * B * B / 8.0;
    double q = D - 0.5 * B * C + std::pow(B, 3) / 8.0;
    double r = E - 0.25 * B * D + B * B * C / 16.0 - 3.0 * std::pow(B, 4) / 256.0;
    double quads[2][2];  // y^2 + k1 y + k0
    int nq = 0;
    if (std::fabs(q) < 1e-14 * (1.0 + std::fabs(p) + std::fabs(r))) {
        double disc = p * p - 4.0 * r;
        if (disc >= 0.0) {
            const double zs[2] = {0.5 * (-p + std::sqrt(disc)), 0.5 * (-p - std::sqrt(disc))};
            for (double z : zs)
                if (z >= 0.0) {
                    quads[nq][0] = 0.0;
                    quads[nq][1] = -z;
                    nq += 1;
                }
        }
    } else {
        double m = cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q);
        if (m > 0.0) {
            double sq = std::sqrt(2.0 * m);
            quads[0][0] = -sq;
            quads[0][1] = 0.5 * p + m + 0.5 * q / sq;
            quads[1][0] = sq;
            quads[1][1] = 0.5 * p + m - 0.5 * q / sq;
            nq = 2;
        }
    }
    for (int j = 0; j < nq; ++j) {
        double k1 = quads[j][0], k0 = quads[j][1];
        double disc = k1 * k1 - 4.0 * k0;
        if (disc < 0.0) {
            // a near-double real root can come out slightly complex: keep its real part (a root of
            // the quartic to within rounding once polished)
            if (disc > -1e-10 * (1.0 + k1 * k1))
                disc = 0.0;
            else
                continue;
        }
        double sq = std::sqrt(disc);
        const double ys[2] = {0.5 * (-k1 + sq), 0.5 * (-k1 - sq)};
        for (double y : ys) {
            double x = y - 0.25 * B;
            for (int k = 0; k < 3; ++k) {
                double f = (((c4 * x + c3) * x + c2) * x + c1) * x + c0;
                double df = ((4.0 * c4 * x + 3.0 * c3) * x + 2.0 * c2) * x + c1;
                if (df == 0.0) break;
                x -= f / df;
            }
            out[n++] = x;
        }
    }
    return n;
}

Interval yaw_interval(const double* p, const double* R, const double* base, const double* top, const double* e,
                      const double* nu, const double* ns, const double* lmin, const double* lmax, double cu,
                      double cs, double yaw_limit, const double* neutral_R) {
    double yaw0 = plate_yaw(R, neutral_R);
    if (std::fabs(yaw0) > yaw_limit) return INFEASIBLE;
    Interval b{-yaw_limit - yaw0, 24, yaw_limit - yaw0, 24, 0};
    double K0[6], K1[6], K2[6], E[12][3], rate[12], margin[12];
    auto split = [&](const double* v, double* par, double* perp, double* x) {
        double s = v[0] * e[0] + v[1] * e[1] + v[2] * e[2];
        for (int k = 0; k < 3; ++k) {
            par[k] = s * e[k];
            perp[k] = v[k] - par[k];
        }
        x[0] = e[1] * v[2] - e[2] * v[1];
        x[1] = e[2] * v[0] - e[0] * v[2];
        x[2] = e[0] * v[1] - e[1] * v[0];
    };
    for (int i = 0; i < 6; ++i) {
        double w[3] = {p[0] - base[3 * i], p[1] - base[3 * i + 1], p[2] - base[3 * i + 2]};
        double bv[3], bpar[3], bperp[3], bx[3];
        mv3(R, top + 3 * i, bv);
        split(bv, bpar, bperp, bx);
        K0[i] = dot3(w, w) + dot3(bv, bv) + 2.0 * dot3(w, bpar);
        K1[i] = 2.0 * dot3(w, bperp);
        K2[i] = 2.0 * dot3(w, bx);
        double dd = K0[i] + K1[i];
        if (dd > lmax[i] * lmax[i] || dd < lmin[i] * lmin[i]) return INFEASIBLE;
        double rho = std::hypot(K1[i], K2[i]);
        double phi = std::atan2(K2[i], K1[i]);
        for (int kind = 0; kind < 2; ++kind) {
            double L2 = kind == 0 ? lmax[i] * lmax[i] : lmin[i] * lmin[i];
            if (rho > 0.0) {
                double c = (L2 - K0[i]) / rho;
                if (std::fabs(c) <= 1.0) {
                    double ac = std::acos(c);
                    double slope = kind == 0 ? -K2[i] : K2[i];
                    bound(wrap(phi + ac), slope, kind * 6 + i, b);
                    bound(wrap(phi - ac), slope, kind * 6 + i, b);
                }
            }
        }
        double m[3], mpar[3], mperp[3], mx[3];
        mv3(R, ns + 3 * i, m);
        split(m, mpar, mperp, mx);
        const double* nui = nu + 3 * i;
        E[i][0] = dot3(w, nui) + dot3(bpar, nui);
        E[i][1] = dot3(bperp, nui);
        E[i][2] = dot3(bx, nui);
        E[6 + i][0] = dot3(w, mpar) + dot3(bv, m);
        E[6 + i][1] = dot3(w, mperp);
        E[6 + i][2] = dot3(w, mx);
        double nb = std::sqrt(dot3(bperp, bperp));
        rate[i] = nb / lmin[i];
        rate[6 + i] = nb / lmin[i] + std::sqrt(dot3(mperp, mperp));
        double norm0 = std::sqrt(dd);
        const int js[2] = {i, 6 + i};
        for (int j : js) {
            double cos_cone = j < 6 ? cu : cs;
            double c0 = (E[j][0] + E[j][1]) / norm0;
            if (c0 < cos_cone) return INFEASIBLE;
            margin[j] = std::acos(cos_cone) - std::acos(std::min(1.0, c0));
        }
    }
    double window = std::max(b.hi, -b.lo);
    for (int j = 0; j < 12; ++j) {
        if (margin[j] > rate[j] * window) continue;  // the cone angle cannot reach its limit in the window
        int i = j % 6;
        double cc = j < 6 ? cu : cs;
        double k = cc * cc;
        double E0 = E[j][0], E1 = E[j][1], E2 = E[j][2];
        double a0 = E0 * E0 + 0.5 * (E1 * E1 + E2 * E2) - k * K0[i];
        double a1 = 2.0 * E0 * E1 - k * K1[i];
        double b1 = 2.0 * E0 * E2 - k * K2[i];
        double a2 = 0.5 * (E1 * E1 - E2 * E2);
        double b2 = E1 * E2;
        double c4 = a0 - a1 + a2, c3 = 2 * b1 - 4 * b2, c2 = 2 * a0 - 6 * a2, c1 = 2 * b1 + 4 * b2, c0 = a0 + a1 + a2;
        double scale = std::max({std::fabs(c4), std::fabs(c3), std::fabs(c2), std::fabs(c1), std::fabs(c0)});
        if (std::fabs(c4) < 1e-14 * scale) continue;  // a root at psi = pi, outside the window
        double roots[4];
        int nroots = quartic_real_roots(c4, c3, c2, c1, c0, roots);
        for (int j2 = 0; j2 < nroots; ++j2) bound(2.0 * std::atan(roots[j2]), b1 + 2.0 * b2, 12 + j, b);
    }
    return b;
}

void carriage(double aux, bool revolute, const double* axis_local, const double* Mrot, const double* Mtrans,
              double* o, double* Rc) {
    if (!revolute) {
        double s[3] = {aux * axis_local[0], aux * axis_local[1], aux * axis_local[2]}, y[3];
        mv3(Mrot, s, y);
        for (int k = 0; k < 3; ++k) o[k] = Mtrans[k] + y[k];
        for (int k = 0; k < 9; ++k) Rc[k] = Mrot[k];
        return;
    }
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double E[9];
    exp_so3_left(aux * axis_local[0], aux * axis_local[1], aux * axis_local[2], I, E);
    for (int k = 0; k < 3; ++k) o[k] = Mtrans[k];
    mm3(Mrot, E, Rc);
}

int plate_from_joints(const double* q, const double* p, const double* R, const double* geo, double tol, double* p1,
                      double* R1, double* pw, double* Rw) {
    Geo gm(geo);
    int it;
    double err;
    int status = fk_newton(q + 1, p, R, gm.base(), gm.top(), tol, 30, p1, R1, &it, &err);
    double o[3], Rc[9], y[3];
    carriage(q[0], gm.revolute(), gm.axis_local(), gm.Mrot(), gm.Mtrans(), o, Rc);
    mv3(Rc, p1, y);
    for (int k = 0; k < 3; ++k) pw[k] = o[k] + y[k];
    mm3(Rc, R1, Rw);
    return status;
}

}  // namespace rss

namespace rss {

FkResult fk_solve(const double* target, size_t n_target, const double* p, const double* R, const double* geo,
                  double tol, int max_iter, bool check, double* p_out, double* R_out) {
    FkResult r{0, 0, 0, -1, -1, 0.0, 0.0};
    if (n_target != 6) {
        r.code = 1;
        return r;
    }
    for (int i = 0; i < 6; ++i)
        if (!finite(target[i])) {
            r.code = 1;
            return r;
        }
    Geo gm(geo);
    const double *lmin = gm.lmin(), *lmax = gm.lmax();
    for (int i = 0; i < 6; ++i)  // a length within the solver's tolerance of its limit is at the limit
        if (target[i] < lmin[i] - tol || target[i] > lmax[i] + tol) {
            r.code = 2;
            r.leg = i;
            return r;
        }
    r.status = fk_newton(target, p, R, gm.base(), gm.top(), tol, max_iter, p_out, R_out, &r.iterations, &r.residual);
    if (r.status != 0) {
        r.code = 3;
        return r;
    }
    if (check) {
        Violation v = worst_violation(p_out, R_out, gm.base(), gm.top(), gm.nu(), gm.ns(), lmin, lmax,
                                      gm.sc(G::CONE_U), gm.sc(G::CONE_S), gm.sc(G::YAW_LIMIT), gm.neutral_R());
        if (!(v.excess <= tol)) {
            r.code = 4;
            r.kind = v.kind;
            r.leg = v.leg;
            r.value = v.value;
        }
    }
    return r;
}

}  // namespace rss

namespace rss {

void lengths_batch(const double* positions, const double* rotations, size_t n, const double* base, const double* top,
                   double* out) {
    for (size_t k = 0; k < n; ++k) lengths(positions + 3 * k, rotations + 9 * k, base, top, out + 6 * k);
}

}  // namespace rss
