#include "allocation.hpp"

#include <algorithm>

namespace rss {

namespace {
// [Rc^T v; Rc^T w]
inline void rotate_twist_in(const double* Rc, const double* t, double* out) {
    mtv3(Rc, t, out);
    mtv3(Rc, t + 3, out + 3);
}
}  // namespace

void tick_state(double aux, const double* pw, const double* p, const double* R, const double* geo, TickState& s) {
    Geo gm(geo);
    bool revolute = gm.revolute();
    double cu = gm.sc(G::COS_U), cs = gm.sc(G::COS_S), aux_lo = gm.sc(G::AUX_LO), aux_hi = gm.sc(G::AUX_HI);
    double margin = gm.sc(G::MARGIN), speed_margin = gm.sc(G::SPEED_MARGIN), vaux = gm.sc(G::VAUX),
           dt = gm.sc(G::DT);
    inverse_jacobian(p, R, gm.base(), gm.top(), s.J, s.L);
    Interval iv;
    double h;
    if (revolute) {
        iv = yaw_interval(p, R, gm.base(), gm.top(), gm.axis_local(), gm.nu(), gm.ns(), gm.lmin(), gm.lmax(), cu, cs,
                          gm.sc(G::YAW_LIMIT), gm.neutral_R());
        h = plate_yaw(R, gm.neutral_R());
    } else {
        iv = x_interval(p, R, gm.base(), gm.top(), gm.axis_local(), gm.nu(), gm.ns(), gm.lmin(), gm.lmax(), cu, cs);
        const double* np_ = gm.neutral_p();
        double d[3] = {p[0] - np_[0], p[1] - np_[1], p[2] - np_[2]};
        h = dot3(d, gm.axis_local());
    }
    double lo = iv.lo + h, hi = iv.hi + h;
    s.lo = lo;
    s.hi = hi;
    s.h = h;
    s.status = iv.status;
    s.ws_plat = hi > lo ? 2.0 * (h - lo) / (hi - lo) - 1.0 : 0.0;
    s.ws_aux = 2.0 * (aux - aux_lo) / (aux_hi - aux_lo) - 1.0;
    double o[3];
    carriage(aux, revolute, gm.axis_local(), gm.Mrot(), gm.Mtrans(), o, s.Rc);
    double cw[6] = {0, 0, 0, 0, 0, 0};
    const double* axis = gm.axis();
    if (revolute) {
        double r[3] = {pw[0] - o[0], pw[1] - o[1], pw[2] - o[2]};
        cw[0] = axis[1] * r[2] - axis[2] * r[1];
        cw[1] = axis[2] * r[0] - axis[0] * r[2];
        cw[2] = axis[0] * r[1] - axis[1] * r[0];
        for (int k = 0; k < 3; ++k) cw[3 + k] = axis[k];
    } else {
        for (int k = 0; k < 3; ++k) cw[k] = axis[k];
    }
    double cw_C[6];
    rotate_twist_in(s.Rc, cw, cw_C);
    mvn(s.J, 6, 6, cw_C, s.share);
    // the plate's yaw rate, linearised: yaw' = g . w_C with g the last row of the rpy-rate map
    double Rr[9];
    mmt3(R, gm.neutral_R(), Rr);
    double cth = std::hypot(Rr[0], Rr[3]);
    double sth = -Rr[6];
    double yaw = revolute ? h : plate_yaw(R, gm.neutral_R());
    s.g[0] = s.g[1] = 0.0;
    if (cth > 1e-9) {
        s.g[0] = std::cos(yaw) * sth / cth;
        s.g[1] = std::sin(yaw) * sth / cth;
    }
    s.g[2] = 1.0;
    double ylim = gm.sc(G::YAW_LIMIT) - 1e-3;  // a milliradian kept free: the exact check absorbs the linearisation
    s.yaw_row[0] = -(s.g[0] * cw_C[3] + s.g[1] * cw_C[4] + s.g[2] * cw_C[5]);
    s.yaw_row[1] = std::min(0.0, (-ylim - yaw) / dt);
    s.yaw_row[2] = std::max(0.0, (ylim - yaw) / dt);
    s.yaw_row[3] = yaw;
    double va = speed_margin * vaux;
    s.lb[0] = std::max(-va, std::min(0.0, (aux_lo - aux) / dt));
    s.ub[0] = std::min(va, std::max(0.0, (aux_hi - aux) / dt));
    const double *lmin = gm.lmin(), *lmax = gm.lmax(), *vleg = gm.vleg();
    for (int i = 0; i < 6; ++i) {
        double vl = speed_margin * vleg[i];
        s.lb[1 + i] = std::max(-vl, std::min(0.0, (lmin[i] + margin - s.L[i]) / dt));
        s.ub[1 + i] = std::min(vl, std::max(0.0, (lmax[i] - margin - s.L[i]) / dt));
    }
}

bool advance(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
             const double* L_prev, const double* geo, Step& out) {
    Geo gm(geo);
    double dt = gm.sc(G::DT);
    out.aux = aux + a_rate * dt;
    for (int k = 0; k < 3; ++k) out.pw[k] = pw[k] + s * t[k] * dt;
    exp_so3_left(s * t[3] * dt, s * t[4] * dt, s * t[5] * dt, Rw, out.Rw);
    double o[3], Rc[9];
    carriage(out.aux, gm.revolute(), gm.axis_local(), gm.Mrot(), gm.Mtrans(), o, Rc);
    double r[3] = {out.pw[0] - o[0], out.pw[1] - o[1], out.pw[2] - o[2]};
    mtv3(Rc, r, out.p);
    mtm3(Rc, out.Rw, out.R);
    bool ok = gm.sc(G::AUX_LO) <= out.aux && out.aux <= gm.sc(G::AUX_HI);
    lengths(out.p, out.R, gm.base(), gm.top(), out.L);
    if (ok) {
        Violation v = worst_violation(out.p, out.R, gm.base(), gm.top(), gm.nu(), gm.ns(), gm.lmin(), gm.lmax(),
                                      gm.sc(G::CONE_U), gm.sc(G::CONE_S), gm.sc(G::YAW_LIMIT), gm.neutral_R());
        ok = v.excess <= 0.0;
    }
    if (ok) {
        const double* vleg = gm.vleg();
        for (int i = 0; i < 6; ++i)
            if (std::fabs(out.L[i] - L_prev[i]) > vleg[i] * dt * (1.0 + 1e-9)) ok = false;
    }
    return ok;
}

bool command_share(const double* J, const double* Rc, const double* t, const double* w, const double* lb,
                   const double* ub, const double* g, double* u, double* kappa_out, double* yaw_s) {
    bool is_finite = true;
    for (int k = 0; k < 6; ++k)
        if (!finite(t[k])) is_finite = false;
    double tC[6];
    rotate_twist_in(Rc, t, tC);
    mvn(J, 6, 6, tC, u);
    *yaw_s = g[0] * tC[3] + g[1] * tC[4] + g[2] * tC[5];
    double kappa = 1.0;
    // a box that holds zero bounds |rate| by its width; one away from zero (acceleration limits)
    // by its farther end
    double ra = std::max({ub[0] - lb[0], std::fabs(lb[0]), std::fabs(ub[0])});
    for (int i = 0; i < 6; ++i) {
        double cap = std::max({ub[1 + i] - lb[1 + i], std::fabs(lb[1 + i]), std::fabs(ub[1 + i])}) +
                     std::fabs(w[i]) * ra;
        double need = std::fabs(u[i]);
        if (need > kappa * cap) kappa = cap > 0.0 ? need / cap : 1e300;
    }
    *kappa_out = kappa;
    return is_finite;
}

void accel_bounds(const double* lb, const double* ub, const double* rates, const double* a, const double* pos,
                  const double* lo, const double* hi, double dt, const double* b, double* lb2, double* ub2) {
    for (int i = 0; i < 7; ++i) {
        double w_lo = rates[i] - a[i] * dt, w_hi = rates[i] + a[i] * dt;
        double d_up = std::max(hi[i] - pos[i], 0.0), d_down = std::max(pos[i] - lo[i], 0.0);
        double up = a[i] * (std::sqrt(b[i] * b[i] + 2.0 * d_up / a[i]) - b[i]);
        double down = a[i] * (std::sqrt(b[i] * b[i] + 2.0 * d_down / a[i]) - b[i]);
        double lo2 = std::max(lb[i], std::max(w_lo, -down));
        double hi2 = std::min(ub[i], std::min(w_hi, up));
        if (lo2 > hi2) {
            lo2 = std::min(std::max(w_lo, lb[i]), ub[i]);
            hi2 = std::min(std::max(w_hi, lb[i]), ub[i]);
        }
        lb2[i] = lo2;
        ub2[i] = hi2;
    }
}

bool band_excess(const double* L1, const double* L0, const double* z_legs, double dt, const double* lmin,
                 const double* lmax, double margin, double* delta) {
    bool out = false;
    double inner = margin - BAND_TOL;
    for (int i = 0; i < 6; ++i) {
        delta[i] = L1[i] - (L0[i] + z_legs[i] * dt);
        if ((L1[i] > lmax[i] - inner && L1[i] > L0[i]) || (L1[i] < lmin[i] + inner && L1[i] < L0[i])) out = true;
    }
    return out;
}

int check_step(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
               const double* L_prev, const double* z_legs, bool use_z, const double* geo, double* delta, Step& out) {
    bool ok = advance(aux, pw, Rw, t, s, a_rate, L_prev, geo, out);
    Geo gm(geo);
    const double zeros[6] = {0, 0, 0, 0, 0, 0};
    bool outside = band_excess(out.L, L_prev, use_z ? z_legs : zeros, gm.sc(G::DT), gm.lmin(), gm.lmax(),
                               gm.sc(G::MARGIN), delta);
    return (ok && !outside) ? 0 : (!ok ? 1 : 2);
}

void qp_rows(double* A, double* lb_qp, double* ub_qp, double* C, double* c_lo, double* c_hi, const double* w,
             const double* share, double kappa, const double* lb, const double* ub, double yaw_a, double yaw_s,
             double yaw_lo, double yaw_hi, bool hard) {
    // A is (m, 8) and C (1, 8)
    C[0] = yaw_a;
    C[7] = yaw_s;
    c_lo[0] = yaw_lo;
    c_hi[0] = yaw_hi;
    for (int i = 0; i < 6; ++i) {
        A[8 * i] = w[i];
        A[8 * i + 7] = -share[i] / kappa;
    }
    if (hard) A[8 * 6] = 1.0;
    for (int i = 0; i < 7; ++i) {
        lb_qp[i] = lb[i];
        ub_qp[i] = ub[i];
    }
}

void track_rates(double aux1, double aux0, const double* L1, const double* L0, double dt, const double* linear,
                 double* rates, double* lin_err, double* err_last, bool valid) {
    rates[0] = (aux1 - aux0) / dt;
    for (int i = 0; i < 6; ++i) {
        rates[1 + i] = (L1[i] - L0[i]) / dt;
        double e = rates[1 + i] - linear[i];
        lin_err[i] = valid ? 2.0 * e - err_last[i] : e;
        err_last[i] = e;
    }
}

double backtrack(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
                 const double* L_prev, const double* geo, Step& out) {
    const double zl[6] = {0, 0, 0, 0, 0, 0};
    double delta[6];
    double lam = 0.5;
    while (true) {
        int code = check_step(aux, pw, Rw, t, lam * s, lam * a_rate, L_prev, zl, false, geo, delta, out);
        if (code == 0) return lam;
        lam *= 0.5;
        if (!(lam > 1e-3)) return 0.0;
    }
}

void store_state(double* X, double aux, const TickState& s) {
    X[X_Q] = aux;
    for (int i = 0; i < 6; ++i) {
        X[X_L + i] = s.L[i];
        X[X_SH + i] = s.share[i];
        for (int j = 0; j < 6; ++j) X[X_J + 6 * i + j] = s.J[6 * i + j];
    }
    for (int i = 0; i < 7; ++i) {
        X[X_LB + i] = s.lb[i];
        X[X_UB + i] = s.ub[i];
    }
    X[X_LO] = s.lo;
    X[X_HI] = s.hi;
    X[X_H] = s.h;
    X[X_WSP] = s.ws_plat;
    X[X_WSA] = s.ws_aux;
    for (int i = 0; i < 3; ++i) {
        X[X_G + i] = s.g[i];
        for (int j = 0; j < 3; ++j) X[X_RC + 3 * i + j] = s.Rc[3 * i + j];
    }
    for (int i = 0; i < 4; ++i) X[X_YAW + i] = s.yaw_row[i];
    X[X_ST] = s.status;
}

int tick_state_into(double aux, const double* pw, const double* p, const double* R, const double* geo, double* X) {
    TickState s;
    tick_state(aux, pw, p, R, geo, s);
    store_state(X, aux, s);
    return s.status;
}

bool prepare_qp(double* X, const double* t, bool valid, const double* acc, bool use_acc, double dt, double* A,
                double* lb_qp, double* ub_qp, double* C, double* c_lo, double* c_hi, bool hard) {
    double lb[7], ub[7];
    if (use_acc) {
        accel_bounds(X + X_LB, X + X_UB, X + X_RT, acc, X + X_Q, acc + 7, acc + 14, dt, acc + 21, lb, ub);
    } else {
        for (int i = 0; i < 7; ++i) {
            lb[i] = X[X_LB + i];
            ub[i] = X[X_UB + i];
        }
    }
    double* lbq = X + X_LBQ;
    double* ubq = X + X_UBQ;
    for (int i = 0; i < 7; ++i) {
        lbq[i] = lb[i];
        ubq[i] = ub[i];
    }
    if (valid)
        for (int i = 0; i < 6; ++i) {
            lbq[1 + i] -= X[X_LE + i];
            ubq[1 + i] -= X[X_LE + i];
        }
    double u[6], kappa, yaw_s;
    bool is_finite = command_share(X + X_J, X + X_RC, t, X + X_SH, lbq, ubq, X + X_G, u, &kappa, &yaw_s);
    for (int i = 0; i < 6; ++i) X[X_U + i] = u[i];
    X[X_KAPPA] = kappa;
    X[X_YAWS] = yaw_s;
    qp_rows(A, lb_qp, ub_qp, C, c_lo, c_hi, X + X_SH, u, kappa, lbq, ubq, X[X_YAW], yaw_s / kappa, X[X_YAW + 1],
            X[X_YAW + 2], hard);
    return is_finite;
}

void store_pose(double* X, const double* pw, const double* Rw, const double* p, const double* R) {
    for (int i = 0; i < 3; ++i) {
        X[X_PW + i] = pw[i];
        X[X_P + i] = p[i];
        for (int j = 0; j < 3; ++j) {
            X[X_RW + 3 * i + j] = Rw[3 * i + j];
            X[X_R + 3 * i + j] = R[3 * i + j];
        }
    }
}

Accept accept_into(const double* t, const double* z, const double* geo, double dt, bool valid, double* X,
                   double* delta_out) {
    double kappa = X[X_KAPPA];
    double s = std::min(1.0, std::max(0.0, z[7])) / kappa;
    double a_rate = std::min(X[X_UBQ], std::max(X[X_LBQ], z[0]));
    const double* z_legs = z + 1;
    double aux = X[X_Q];
    double pw[3], Rw[9], L[6];
    for (int k = 0; k < 3; ++k) pw[k] = X[X_PW + k];
    for (int k = 0; k < 9; ++k) Rw[k] = X[X_RW + k];
    for (int k = 0; k < 6; ++k) L[k] = X[X_L + k];
    bool ok = false;
    double delta[6];
    Step st;
    int code = check_step(aux, pw, Rw, t, s >= 1.0 - 1e-6 ? 1.0 : s, a_rate, L, z_legs, true, geo, delta, st);
    if (code == 0) {
        ok = true;
        if (s >= 1.0 - 1e-6) s = 1.0;
    } else if (s >= 1.0 - 1e-6 && s < 1.0) {  // the full command refused: the QP's own scale
        code = check_step(aux, pw, Rw, t, s, a_rate, L, z_legs, true, geo, delta, st);
        ok = code == 0;
    }
    if (ok) {
        TickState ts;
        tick_state(st.aux, st.pw, st.p, st.R, geo, ts);
        double linear[6];
        for (int i = 0; i < 6; ++i) linear[i] = s * X[X_U + i] - a_rate * X[X_SH + i];
        track_rates(st.aux, aux, ts.L, L, dt, linear, X + X_RT, X + X_LE, X + X_EL, valid);
        store_state(X, st.aux, ts);
        store_pose(X, st.pw, st.Rw, st.p, st.R);
    }
    if (code == 2)
        for (int i = 0; i < 6; ++i) delta_out[i] = delta[i];
    return Accept{ok, s, a_rate, code};
}

bool qp_feasible(const double* A, const double* lb, const double* ub, const double* C, double yl, double yu, bool hard,
                 double tol) {
    // the legs' rates are fixed by the equality, l' = -A[:6, 0] a' - A[:6, 7] s, so the feasible
    // set is a polygon in (a', s): empty exactly when none of the pairwise intersections of its
    // edges' lines satisfies every row
    const int n = 6;
    const int m = 2 + 2 * n + 2 + 2 + (hard ? 2 : 0);
    double G[20][2], h[20];
    int k = 0;
    auto row = [&](double g0, double g1, double hv) {
        G[k][0] = g0;
        G[k][1] = g1;
        h[k] = hv;
        ++k;
    };
    row(1.0, 0.0, ub[0]);
    row(-1.0, 0.0, -lb[0]);
    for (int i = 0; i < n; ++i) {
        double a0 = -A[8 * i], a7 = -A[8 * i + 7];
        row(a0, a7, ub[1 + i]);
        row(-a0, -a7, -lb[1 + i]);
    }
    row(0.0, 1.0, ub[7]);
    row(0.0, -1.0, -lb[7]);
    row(C[0], C[7], yu);
    row(-C[0], -C[7], -yl);
    if (hard) {  // a' - rate s = 0
        row(A[8 * 6], A[8 * 6 + 7], 0.0);
        row(-A[8 * 6], -A[8 * 6 + 7], 0.0);
    }
    // holding still, (0, 0), is feasible whenever every bound admits zero rates
    bool zero = true;
    for (int r = 0; r < m; ++r)
        if (0.0 > h[r] + tol * (1.0 + std::fabs(h[r]))) {
            zero = false;
            break;
        }
    if (zero) return true;
    for (int i = 0; i < m; ++i)
        for (int j = i + 1; j < m; ++j) {
            double det = G[i][0] * G[j][1] - G[i][1] * G[j][0];
            if (std::fabs(det) < 1e-300) continue;
            double x0 = (h[i] * G[j][1] - G[i][1] * h[j]) / det;
            double x1 = (G[i][0] * h[j] - h[i] * G[j][0]) / det;
            bool ok = true;
            for (int r = 0; r < m; ++r)
                if (G[r][0] * x0 + G[r][1] * x1 > h[r] + tol * (1.0 + std::fabs(h[r]))) {
                    ok = false;
                    break;
                }
            if (ok) return true;
        }
    return false;
}

bool qp_met(const double* H, const double* g, const double* A, const double* lb, const double* ub, const double* C,
            double yl, double yu, bool hard, double* x, double* y, double* z) {
    if (lb[7] > 1.0 || ub[7] < 1.0) return false;
    double Ha = H[0], Hl = H[8 + 1], Hs = H[8 * 7 + 7], g0 = g[0], gs = g[7];
    double c0 = C[0], c7 = C[7];
    auto Ai0 = [&](int i) { return A[8 * i]; };
    auto Ai7 = [&](int i) { return A[8 * i + 7]; };
    // at s = 1 the legs' rates are l = v - w a', with v = -A[:6, 7] and w = A[:6, 0]
    int row = -1;  // the bound that clamps a': 0 the aux box, 1 + i leg i, 7 the yaw row
    double side = 0.0;  // +1 above
    double a, rate = 0.0;
    if (hard) {
        rate = -Ai7(6);
        a = rate;
    } else {
        double ww = 0.0, wv = 0.0;
        for (int i = 0; i < 6; ++i) {
            ww += Ai0(i) * Ai0(i);
            wv -= Ai0(i) * Ai7(i);
        }
        double best = (Hl * wv - g0) / (Ha + Hl * ww);  // the minimiser of Ha a^2/2 + g0 a + Hl |v - w a|^2/2
        double lo = lb[0], hi = ub[0];
        int row_lo = 0, row_hi = 0;
        for (int i = 0; i < 6; ++i) {
            double w = Ai0(i), v = -Ai7(i), a_lo, a_hi;
            if (w > 0.0) {
                a_lo = (v - ub[1 + i]) / w;
                a_hi = (v - lb[1 + i]) / w;
            } else if (w < 0.0) {
                a_lo = (v - lb[1 + i]) / w;
                a_hi = (v - ub[1 + i]) / w;
            } else {
                continue;  // the leg's rate is v whatever a' is: checked below
            }
            if (a_lo > lo) {
                lo = a_lo;
                row_lo = 1 + i;
            }
            if (a_hi < hi) {
                hi = a_hi;
                row_hi = 1 + i;
            }
        }
        if (c0 != 0.0) {
            double a_lo = (yl - c7) / c0, a_hi = (yu - c7) / c0;
            if (c0 < 0.0) std::swap(a_lo, a_hi);
            if (a_lo > lo) {
                lo = a_lo;
                row_lo = 7;
            }
            if (a_hi < hi) {
                hi = a_hi;
                row_hi = 7;
            }
        }
        if (lo > hi) return false;
        a = best;
        if (best > hi) {
            a = hi;
            row = row_hi;
            side = 1.0;
        } else if (best < lo) {
            a = lo;
            row = row_lo;
            side = -1.0;
        }
    }
    if (a < lb[0] - MET_TOL || a > ub[0] + MET_TOL) return false;
    double yaw = c0 * a + c7;
    if (yaw < yl - MET_TOL || yaw > yu + MET_TOL) return false;
    x[0] = a;
    x[7] = 1.0;
    double df_a = Ha * a + g0;  // the cost's slopes at (a', 1)
    double df_s = Hs + gs;
    for (int i = 0; i < 6; ++i) {
        double li = -Ai7(i) - Ai0(i) * a;
        if (li < lb[1 + i] - MET_TOL || li > ub[1 + i] + MET_TOL) return false;
        x[1 + i] = li;
        y[i] = -Hl * li;  // a leg off its bounds: its row's multiplier from the slope in l_i
        df_a -= Hl * li * Ai0(i);
        df_s -= Hl * li * Ai7(i);
    }
    for (int k = 0; k < 9; ++k) z[k] = 0.0;
    if (hard) {  // a' = rate s, its row's multiplier from the slope in a'
        y[6] = -df_a;
        z[8] = -df_s - df_a * rate;
        return z[8] >= 0.0;
    }
    bool ok;
    if (row == 0) {
        z[1] = -df_a;
        ok = z[1] * side >= 0.0;
        z[8] = -df_s;
    } else if (row > 0 && row <= 6) {  // leg i's bound: its box multiplier k, from the slope in a'
        int i = row - 1;
        double k = df_a / Ai0(i);
        y[i] -= k;
        z[1 + row] = k;
        ok = k * (side * Ai0(i) < 0.0 ? 1.0 : -1.0) >= 0.0;  // above when side w < 0
        z[8] = k * Ai7(i) - df_s;
    } else if (row == 7) {  // the yaw row, above when side c0 > 0
        z[0] = -df_a / c0;
        ok = z[0] * (side * c0 > 0.0 ? 1.0 : -1.0) >= 0.0;
        z[8] = -df_s - c7 * z[0];
    } else {  // a' within its interval: only s <= 1 is active
        ok = true;
        z[8] = -df_s;
    }
    return ok && z[8] >= 0.0;
}

}  // namespace rss
