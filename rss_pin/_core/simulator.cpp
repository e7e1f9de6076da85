#include "simulator.hpp"

#include <algorithm>
#include <stdexcept>

#include "hardware.hpp"

namespace rss {

void body_wrench(const double* pi, const double* R_0S, const double* v, const double* a, const double* g,
                 double* out) {
    // Newton-Euler of one rigid body about the origin of {S}: f = m abar + alpha x h + w x (w x h),
    // tau = I_O alpha + w x I_O w + h x abar, abar = a_lin + w x v_lin - R^T g, h = m c
    double m = pi[0];
    const double* h = pi + 1;
    const double I_O[9] = {pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9]};
    const double* w = v + 3;
    const double* al = a + 3;
    double wv[3], Rg[3], abar[3];
    cross3(w, v, wv);
    mtv3(R_0S, g, Rg);
    for (int k = 0; k < 3; ++k) abar[k] = a[k] + wv[k] - Rg[k];
    double t1[3], wh[3], t2[3];
    cross3(al, h, t1);
    cross3(w, h, wh);
    cross3(w, wh, t2);
    for (int k = 0; k < 3; ++k) out[k] = m * abar[k] + t1[k] + t2[k];
    double Ia[3], Iw[3], wIw[3], ha[3];
    mv3(I_O, al, Ia);
    mv3(I_O, w, Iw);
    cross3(w, Iw, wIw);
    cross3(h, abar, ha);
    for (int k = 0; k < 3; ++k) out[3 + k] = Ia[k] + wIw[k] + ha[k];
}

namespace {

inline double row3(const double* A, int i, double x0, double x1, double x2) {
    double acc = 0.0;
    acc += A[3 * i] * x0;
    acc += A[3 * i + 1] * x1;
    acc += A[3 * i + 2] * x2;
    return acc;
}

inline double col3(const double* A, int i, double x0, double x1, double x2) {
    double acc = 0.0;
    acc += A[i] * x0;
    acc += A[3 + i] * x1;
    acc += A[6 + i] * x2;
    return acc;
}

// the angular velocity R I^-1 R^T L
inline void omega3(const double* R, const double* Iinv, const double* L, double* w) {
    double t0 = col3(R, 0, L[0], L[1], L[2]), t1 = col3(R, 1, L[0], L[1], L[2]), t2 = col3(R, 2, L[0], L[1], L[2]);
    double s0 = row3(Iinv, 0, t0, t1, t2), s1 = row3(Iinv, 1, t0, t1, t2), s2 = row3(Iinv, 2, t0, t1, t2);
    w[0] = row3(R, 0, s0, s1, s2);
    w[1] = row3(R, 1, s0, s1, s2);
    w[2] = row3(R, 2, s0, s1, s2);
}

// |a| > 0 for some component (false with a NaN, whose maximum is NaN)
inline bool any_nonzero(const double* a) {
    if (a[0] != a[0] || a[1] != a[1] || a[2] != a[2]) return false;
    return std::fabs(a[0]) > 0.0 || std::fabs(a[1]) > 0.0 || std::fabs(a[2]) > 0.0;
}

}  // namespace

void body_step(const double* c, const double* v, const double* R, const double* L, const double* Iinv, double mass,
               const double* W, const double* Phi, const double* Gam, const double* origin, double h, double* c1,
               double* v1, double* R1, double* L1) {
    // the translation by the exact propagator Phi, Gam under f / m, the momentum L + tau h, the
    // rotation by three fixed-point passes of the implicit midpoint (outputs may not alias inputs)
    double f0 = W[0] / mass, f1 = W[1] / mass, f2 = W[2] / mass;
    for (int i = 0; i < 6; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 3; ++j) acc += Phi[6 * i + j] * (c[j] - origin[j]);
        for (int j = 0; j < 3; ++j) acc += Phi[6 * i + 3 + j] * v[j];
        double y = acc + row3(Gam, i, f0, f1, f2);
        if (i < 3)
            c1[i] = y + origin[i];
        else
            v1[i - 3] = y;
    }
    for (int i = 0; i < 3; ++i) L1[i] = L[i] + W[3 + i] * h;
    double a[3];
    omega3(R, Iinv, L, a);
    for (int k = 0; k < 9; ++k) R1[k] = R[k];
    if (any_nonzero(a) || any_nonzero(L1)) {
        for (int it = 0; it < 3; ++it) {
            double b[3];
            omega3(R1, Iinv, L1, b);
            exp_so3_left(0.5 * (a[0] + b[0]) * h, 0.5 * (a[1] + b[1]) * h, 0.5 * (a[2] + b[2]) * h, R, R1);
        }
    }
}

void pair_kinematics(const Face& f, const double* ca, const double* Ra, const double* va, const double* wa,
                     const double* cb, const double* Rb, const double* vb, const double* wb, PairState& s) {
    double rx[3], fb[3], vx[3], vf[3], rel[3], xc[3], t[3];
    mv3(Ra, f.tip, rx);
    for (int k = 0; k < 3; ++k) s.x[k] = ca[k] + rx[k];
    mv3(Rb, f.face, fb);
    for (int k = 0; k < 3; ++k) fb[k] += cb[k];
    mv3(Rb, f.normal, s.n);
    double fx[3] = {fb[0] - s.x[0], fb[1] - s.x[1], fb[2] - s.x[2]};
    s.d = dot3(fx, s.n);
    cross3(wa, rx, t);
    for (int k = 0; k < 3; ++k) vx[k] = va[k] + t[k];
    for (int k = 0; k < 3; ++k) xc[k] = s.x[k] - cb[k];
    cross3(wb, xc, t);
    for (int k = 0; k < 3; ++k) vf[k] = vb[k] + t[k];
    for (int k = 0; k < 3; ++k) rel[k] = vf[k] - vx[k];
    s.dd = dot3(rel, s.n);
    for (int k = 0; k < 3; ++k) s.slip[k] = -(rel[k] - s.dd * s.n[k]);
    s.inside = true;
    if (f.half > 0.0) {
        double xf[3] = {s.x[0] - fb[0], s.x[1] - fb[1], s.x[2] - fb[2]};
        double dn = dot3(xf, s.n);
        double off[3], loc[3];
        for (int k = 0; k < 3; ++k) off[k] = xf[k] - dn * s.n[k];
        mtv3(Rb, off, loc);
        double worst = std::max({std::fabs(loc[0]), std::fabs(loc[1]), std::fabs(loc[2])});
        s.inside = worst <= f.half;
        if (loc[0] != loc[0] || loc[1] != loc[1] || loc[2] != loc[2]) s.inside = false;
    }
    for (int k = 0; k < 3; ++k) {
        s.Ua[k] = s.n[k];
        s.Ub[k] = -s.n[k];
    }
    cross3(rx, s.n, t);
    for (int k = 0; k < 3; ++k) s.Ua[3 + k] = t[k];
    cross3(xc, s.n, t);
    for (int k = 0; k < 3; ++k) s.Ub[3 + k] = -t[k];
}

void pair_state(const Face& f, const double* ca, const double* Ra, const double* va, const double* La,
                const double* Iia, const double* cb, const double* Rb, const double* vb, const double* Lb,
                const double* Iib, PairState& s) {
    double wa[3], wb[3];
    omega3(Ra, Iia, La, wa);
    omega3(Rb, Iib, Lb, wb);
    pair_kinematics(f, ca, Ra, va, wa, cb, Rb, vb, wb, s);
}

namespace {
inline void step_body(Body& x, const double* W, const double* Phi, const double* Gam, const double* origin,
                      double h) {
    double c1[3], v1[3], R1[9], L1[3];
    body_step(x.c, x.v, x.R, x.L, x.Iinv, x.mass, W, Phi, Gam, origin, h, c1, v1, R1, L1);
    for (int k = 0; k < 3; ++k) {
        x.c[k] = c1[k];
        x.v[k] = v1[k];
        x.L[k] = L1[k];
    }
    for (int k = 0; k < 9; ++k) x.R[k] = R1[k];
}
}  // namespace

void pair_step_held(Body& a, Body& b, const double* Wa, const double* Wb, double f, const double* Ua,
                    const double* Ub, const double* Phi, const double* Gam, const double* origin, double h,
                    double* fa, double* fb) {
    double Ha[6], Hb[6];
    for (int i = 0; i < 6; ++i) {
        Ha[i] = Wa[i] - f * Ua[i];
        Hb[i] = Wb[i] - f * Ub[i];
    }
    step_body(a, Ha, Phi, Gam, origin, h);
    step_body(b, Hb, Phi, Gam, origin, h);
    *fa = Ha[0];
    *fb = Hb[0];
}

bool pair_advance_held(const Face& f, Body& a, Body& b, const double* Wa, const double* Wb, double force, bool ready,
                       double meeting, double margin, const double* Phi, const double* Gam, const double* origin,
                       double h, double* U, double* fa, double* fb) {
    PairState s;
    pair_state(f, a.c, a.R, a.v, a.L, a.Iinv, b.c, b.R, b.v, b.L, b.Iinv, s);
    if (ready && s.inside && s.d + std::fabs(s.dd) * h + margin > meeting) {
        for (int i = 0; i < 6; ++i) {
            U[i] = s.Ua[i];
            U[6 + i] = s.Ub[i];
        }
        for (int i = 0; i < 3; ++i) U[12 + i] = s.n[i];
        *fa = *fb = 0.0;
        return false;
    }
    pair_step_held(a, b, Wa, Wb, force, s.Ua, s.Ub, Phi, Gam, origin, h, fa, fb);
    return true;
}

double model_force(const double* theta, double s, double ds) {
    if (!(s > 0.0)) return 0.0;
    double n = theta[MODEL_N];
    double sn = theta[MODEL_AN] != 0.0 || theta[MODEL_CN] != 0.0 ? (n == 1.5 ? s * std::sqrt(s) : std::pow(s, n)) : 0.0;
    double f = theta[MODEL_A1] * s + theta[MODEL_AN] * sn + theta[MODEL_A3] * s * s * s +
               ds * (theta[MODEL_C0] + theta[MODEL_CN] * sn);
    return std::max(0.0, f);
}

void model_contact(const double* ca, const double* va, const double* Ra, const double* La, const double* Iia,
                   const double* cb, const double* vb, const double* Rb, const double* Lb, const double* Iib,
                   const Face& fc, const double* theta, double* Wa, double* Wb) {
    // theta (MODEL_SIZE): the contact model f = max(0, a1 s + an s^n + a3 s^3 + s' (c0 + cn s^n)) once
    // s = d - d0 > 0, and Coulomb's friction mu f against the tip's slip, regularised below slip [m/s]
    for (int i = 0; i < 6; ++i) Wa[i] = Wb[i] = 0.0;
    double rx[3], x[3], f0[3], n[3];
    mv3(Ra, fc.tip, rx);
    for (int k = 0; k < 3; ++k) x[k] = ca[k] + rx[k];
    mv3(Rb, fc.face, f0);
    for (int k = 0; k < 3; ++k) f0[k] += cb[k];
    mv3(Rb, fc.normal, n);
    double fx[3] = {f0[0] - x[0], f0[1] - x[1], f0[2] - x[2]};
    double d = dot3(fx, n);
    double sd = d - theta[MODEL_D0];
    if (!(sd > 0.0)) return;
    double xf[3] = {x[0] - f0[0], x[1] - f0[1], x[2] - f0[2]};
    double xn = dot3(xf, n);
    double off[3], loc[3];
    for (int i = 0; i < 3; ++i) off[i] = xf[i] - xn * n[i];
    mtv3(Rb, off, loc);
    double worst = std::max({std::fabs(loc[0]), std::fabs(loc[1]), std::fabs(loc[2])});
    if (loc[0] != loc[0] || loc[1] != loc[1] || loc[2] != loc[2]) worst = NAN;
    if (worst > fc.half) return;
    double t[3], wa[3], wb[3];
    omega3(Ra, Iia, La, wa);
    omega3(Rb, Iib, Lb, wb);
    double vx[3], vf[3], xc[3];
    cross3(wa, rx, t);
    for (int i = 0; i < 3; ++i) vx[i] = va[i] + t[i];
    for (int i = 0; i < 3; ++i) xc[i] = x[i] - cb[i];
    cross3(wb, xc, t);
    for (int i = 0; i < 3; ++i) vf[i] = vb[i] + t[i];
    double rel[3] = {vf[0] - vx[0], vf[1] - vx[1], vf[2] - vx[2]};
    double dd = dot3(rel, n);
    double f = model_force(theta, sd, dd);
    if (f <= 0.0) return;
    double F[3] = {f * n[0], f * n[1], f * n[2]};
    double mu = theta[MODEL_MU];
    if (mu > 0.0) {
        double rn = dot3(rel, n);
        double slip[3];
        for (int i = 0; i < 3; ++i) slip[i] = -(rel[i] - rn * n[i]);
        double s = std::sqrt(dot3(slip, slip));
        if (s > 0.0) {
            double c = mu * f / std::max(s, theta[MODEL_SLIP]);
            for (int i = 0; i < 3; ++i) F[i] = F[i] - c * slip[i];
        }
    }
    double xa[3] = {x[0] - ca[0], x[1] - ca[1], x[2] - ca[2]};
    double mF[3] = {-F[0], -F[1], -F[2]};
    for (int i = 0; i < 3; ++i) {
        Wa[i] = F[i];
        Wb[i] = -F[i];
    }
    cross3(xa, F, Wa + 3);
    cross3(xc, mF, Wb + 3);
}

void substep_pair(Body& a, Body& b, const double* held_a, const double* held_b, const Face& f, const double* theta,
                  const double* Phi_h, const double* Gam_h, const double* Phi_2, const double* Gam_2,
                  const double* origin, double h, int n, double* mean_wrench) {
    double imp[6] = {0, 0, 0, 0, 0, 0};
    double Wa[6], Wb[6], Ha[6], Hb[6];
    double ca2[3], va2[3], Ra2[9], La2[3], cb2[3], vb2[3], Rb2[9], Lb2[3];
    for (int it = 0; it < n; ++it) {
        model_contact(a.c, a.v, a.R, a.L, a.Iinv, b.c, b.v, b.R, b.L, b.Iinv, f, theta, Wa, Wb);
        for (int i = 0; i < 6; ++i) {
            Ha[i] = held_a[i] + Wa[i];
            Hb[i] = held_b[i] + Wb[i];
        }
        body_step(a.c, a.v, a.R, a.L, a.Iinv, a.mass, Ha, Phi_2, Gam_2, origin, 0.5 * h, ca2, va2, Ra2, La2);
        body_step(b.c, b.v, b.R, b.L, b.Iinv, b.mass, Hb, Phi_2, Gam_2, origin, 0.5 * h, cb2, vb2, Rb2, Lb2);
        model_contact(ca2, va2, Ra2, La2, a.Iinv, cb2, vb2, Rb2, Lb2, b.Iinv, f, theta, Wa, Wb);
        for (int i = 0; i < 6; ++i) {
            Ha[i] = held_a[i] + Wa[i];
            Hb[i] = held_b[i] + Wb[i];
        }
        step_body(a, Ha, Phi_h, Gam_h, origin, h);
        step_body(b, Hb, Phi_h, Gam_h, origin, h);
        for (int i = 0; i < 6; ++i) imp[i] += Wa[i] * h;
    }
    for (int i = 0; i < 6; ++i) mean_wrench[i] = imp[i] / (n * h);
}

double body_energy(double mass, const double* v, const double* R, const double* Iinv, const double* L) {
    double w[3];
    omega3(R, Iinv, L, w);
    return 0.5 * mass * dot3(v, v) + 0.5 * dot3(w, L);
}

void plate_twist(const double* R_B, const double* c_B, const double* R_0L, const double* p_0L, const double* R_BP,
                 const double* p_BP, const double* pw, const double* Rw, double dt, double* out) {
    double T[9], R[9], t[3], p[3], Rr[9], w[3];
    mm3(R_B, R_BP, T);
    mm3(R_0L, T, R);
    mv3(R_B, p_BP, t);
    for (int k = 0; k < 3; ++k) t[k] += c_B[k];
    mv3(R_0L, t, p);
    for (int k = 0; k < 3; ++k) p[k] += p_0L[k];
    for (int k = 0; k < 3; ++k) out[k] = (p[k] - pw[k]) / dt;
    mmt3(R, Rw, Rr);
    log3(Rr, w);
    for (int k = 0; k < 3; ++k) out[3 + k] = w[k] / dt;
}

// --- the servo and the commanded history ------------------------------------------------------------

void servo_step_matrix(double lag, double omega, double zeta, double h, double* M) {
    double A[16] = {0};
    if (lag > 0.0) {
        A[0] = -1.0 / lag;
        A[3] = -1.0;
    }
    if (omega > 0.0) {
        A[4 + 2] = 1.0;
        A[4 + 3] = -1.0;
        A[8 + 0] = omega * omega;  // the second order follows the lag's output (or u itself)
        A[8 + 1] = -omega * omega;
        A[8 + 2] = -2.0 * zeta * omega;
    }
    for (int k = 0; k < 16; ++k) A[k] *= h;
    expm_small(A, 4, M);
}

void servo_steady(double lag, double omega, double zeta, double r, double* z) {
    z[0] = -r * lag;
    z[1] = z[0] - (omega > 0.0 ? 2.0 * zeta * r / omega : 0.0);
    z[2] = omega > 0.0 ? r : 0.0;
}

int64_t dropped(double* B, size_t size, int head, int width, int64_t k) {
    int64_t cap = (static_cast<int64_t>(size) - head) / (1 + width);
    int64_t n = static_cast<int64_t>(B[0]);
    double* T = B + head;
    double* V = B + head + cap;
    for (int64_t i = 0; i < n - k; ++i) {
        T[i] = T[i + k];
        for (int c = 0; c < width; ++c) V[width * i + c] = V[width * (i + k) + c];
    }
    B[0] = static_cast<double>(n - k);
    return n - k;
}

namespace {

// servo_step_matrix for a step of h from a cache of the last two step lengths in B[at:at + 35]
// (the slot to fill next, then each the length and the 4 x 4 matrix), filled in turn
const double* cached_step_at(double* B, int at, double lag, double omega, double zeta, double h) {
    for (int k = 0; k < 2; ++k) {
        int c = at + 1 + 17 * k;
        if (B[c] == h) return B + c + 1;
    }
    int k = static_cast<int>(B[at]);
    B[at] = 1.0 - k;
    int c = at + 1 + 17 * k;
    B[c] = h;
    servo_step_matrix(lag, omega, zeta, h, B + c + 1);
    return B + c + 1;
}

inline void mv4(const double* M, const double* z, double* y) {
    for (int i = 0; i < 4; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 4; ++j) acc += M[4 * i + j] * z[j];
        y[i] = acc;
    }
}

// whether an axis's servo (lag, omega, zeta) is none: its reached motion is its command
inline bool servo_none(const double* s) { return s[SERVO_LAG] <= 0.0 && s[SERVO_OMEGA] <= 0.0; }

// axis c's step matrix for a step of h: its own cache (35 values an axis from ``cache``), or the
// axis before's when their servos agree
const double* axis_step(double* B, int cache, const double* servo, int c, double h, const double* before) {
    const double* s = servo + 3 * c;
    if (c > 0 && before != nullptr && s[0] == s[-3] && s[1] == s[-2] && s[2] == s[-1]) return before;
    return cached_step_at(B, cache + 35 * c, s[SERVO_LAG], s[SERVO_OMEGA], s[SERVO_ZETA], h);
}

// each joint's servo output deviation (7,) at tq within the tick that ends at T[k]
void servo_lead(double* B, const double* T, const double* V, int64_t n, int64_t k, double tq, double* out) {
    for (int i = 0; i < 7; ++i) out[i] = 0.0;
    if (k < 1 || k >= n) return;
    const double* servo = B + M_SV;
    double h = tq - T[k - 1];
    double z[4], y[4];
    bool whole = h >= T[k] - T[k - 1];
    const double* M = nullptr;
    for (int i = 0; i < 7; ++i) {
        if (servo_none(servo + 3 * i)) {
            M = nullptr;
            continue;
        }
        const double* s = servo + 3 * i;
        const double* e = V + M_W * (whole ? k : k - 1) + M_WS + 3 * i;
        z[0] = e[0];
        z[1] = e[1];
        z[2] = e[2];
        if (whole) {
            out[i] = servo_output(s[SERVO_OMEGA], z);
            continue;
        }
        M = axis_step(B, M_SC, servo, i, h, M);
        z[3] = V[M_W * k + M_WQ + i];
        mv4(M, z, y);
        out[i] = servo_output(s[SERVO_OMEGA], y);
    }
}

bool any_servo(const double* servo) {
    // (whether any joint has a servo: without one, the commanded motion is the reached one)
    for (int i = 0; i < 7; ++i)
        if (!servo_none(servo + 3 * i)) return true;
    return false;
}

}  // namespace

bool cmd_push(double* B, size_t size, double t, const double* R, const double* p, const double* q) {
    int64_t cap = (static_cast<int64_t>(size) - M_T) / (1 + M_W);
    int64_t n = static_cast<int64_t>(B[M_N]);
    if (n < 0 || n >= cap) throw std::invalid_argument("the commanded history is full (grow it: _kernels.grown)");
    double* T = B + M_T;
    double* V = B + M_T + cap;
    for (int i = 0; i < M_W; ++i) V[M_W * n + i] = 0.0;
    if (n > 0) {
        double h = t - T[n - 1];
        double v[6];
        body_twist(B + M_R, B + M_P, R, p, h, v);
        for (int i = 0; i < 6; ++i) V[M_W * n + i] = v[i];
        double* rates = V + M_W * n + M_WQ;
        for (int i = 0; i < 7; ++i) rates[i] = h > 0.0 ? (q[i] - B[M_Q + i]) / h : 0.0;
        const double* servo = B + M_SV;
        if (h > 0.0 && any_servo(servo)) {
            double z[4], y[4];
            const double* M = nullptr;
            for (int i = 0; i < 7; ++i) {
                if (servo_none(servo + 3 * i)) {
                    M = nullptr;
                    continue;
                }
                const double* s = servo + 3 * i;
                M = axis_step(B, M_SC, servo, i, h, M);
                double* e = V + M_W * (n - 1) + M_WS + 3 * i;
                if (n == 1) servo_steady(s[SERVO_LAG], s[SERVO_OMEGA], s[SERVO_ZETA], rates[i], e);
                z[0] = e[0];
                z[1] = e[1];
                z[2] = e[2];
                z[3] = rates[i];
                mv4(M, z, y);
                double* out = V + M_W * n + M_WS + 3 * i;
                out[0] = y[0];
                out[1] = y[1];
                out[2] = y[2];
            }
        }
    }
    T[n] = t;
    B[M_N] = static_cast<double>(n + 1);
    for (int i = 0; i < 3; ++i) B[M_P + i] = p[i];
    for (int i = 0; i < 9; ++i) B[M_R + i] = R[i];
    for (int i = 0; i < 7; ++i) B[M_Q + i] = q[i];
    return n + 1 == cap;
}

bool any_servo_of(const double* B) { return any_servo(B + M_SV); }

void cmd_motion(double* B, size_t size, double t, double dt, double* out) {
    int64_t cap = (static_cast<int64_t>(size) - M_T) / (1 + M_W);
    int64_t n = static_cast<int64_t>(B[M_N]);
    const double* T = B + M_T;
    const double* V = B + M_T + cap;
    for (int c = 0; c < MOTION_SIZE; ++c) out[c] = 0.0;
    if (n == 0) return;  // nothing commanded yet: at rest
    int64_t j = n - 1;
    while (j > 2 && T[j] > t + 1e-12) --j;
    if (j > 8) {
        n = dropped(B, size, M_T, M_W, j - 3);
        j = 3;
    }
    bool inside = j + 1 < n && T[j] < t;
    // the row before j; with a single pose the history's last row, zero (the twist from rest)
    int64_t before = j > 0 ? j - 1 : cap - 1;
    if (inside) {
        double s = (t - T[j]) / (T[j + 1] - T[j]);
        for (int c = 0; c < 6; ++c) {
            double v1 = V[M_W * j + c], v0 = V[M_W * before + c], v2 = V[M_W * (j + 1) + c];
            double a1 = (v1 - v0) / dt, a2 = (v2 - v1) / dt;
            out[c] = v1 + s * (v2 - v1);
            out[6 + c] = a1 + s * (a2 - a1);
        }
    } else {
        for (int c = 0; c < 6; ++c) {
            out[c] = V[M_W * j + c];
            out[6 + c] = (V[M_W * j + c] - V[M_W * before + c]) / dt;
        }
    }
    if (any_servo(B + M_SV)) {
        // each joint's servo deviation at t, a tick before and two: the rate over each interval, its change
        double e0[7], e1[7], e2[7];
        if (inside) {
            servo_lead(B, T, V, n, j + 1, t, e0);
            servo_lead(B, T, V, n, j, t - dt, e1);
            if (j >= 2)
                servo_lead(B, T, V, n, j - 1, t - 2.0 * dt, e2);
            else
                std::copy(e1, e1 + 7, e2);
        } else {
            servo_lead(B, T, V, n, j, T[j], e0);
            if (j >= 1)
                servo_lead(B, T, V, n, j - 1, T[j - 1], e1);
            else
                std::copy(e0, e0 + 7, e1);
            if (j >= 2)
                servo_lead(B, T, V, n, j - 2, T[j - 2], e2);
            else
                std::copy(e1, e1 + 7, e2);
        }
        for (int c = 0; c < 7; ++c) {
            double d0 = (e0[c] - e1[c]) / dt, d1 = (e1[c] - e2[c]) / dt;
            out[12 + c] = d0;
            out[19 + c] = (d0 - d1) / dt;
        }
    }
}

// --- the emulated lab's platforms -------------------------------------------------------------------

namespace {

// the plate from the joints q by forward kinematics warm-started from st, and its pose in {0} and in
// {L}, into st (st unchanged on a failure)
int place_unit(const double* q, double* st, const double* geo, const double* cst, double* pw, double* Rw) {
    double p1[3], R1[9];
    int status = plate_from_joints(q, st + U_P, st + U_R, geo, 1e-10, p1, R1, pw, Rw);
    if (status) return status;
    for (int k = 0; k < 3; ++k) st[U_P + k] = p1[k];
    for (int k = 0; k < 9; ++k) st[U_R + k] = R1[k];
    const double* RL0 = cst + C_RL0;
    mm3(RL0, Rw, st + U_RL);
    double y[3];
    mv3(RL0, pw, y);
    for (int k = 0; k < 3; ++k) st[U_PL + k] = y[k] + cst[C_PL0 + k];
    return 0;
}

// the wrench that moves the hardware of cst with the plate at Rw and its body motion v, a
void moving_wrench(const double* cst, const double* Rw, const double* v, const double* a, double* out) {
    const double* X = cst + C_XSP;
    double R[9], vs[6], as[6];
    mm3(Rw, cst + C_RPS, R);
    mvn(X, 6, 6, v, vs);
    mvn(X, 6, 6, a, as);
    body_wrench(cst + C_PI, R, vs, as, cst + C_G, out);
}

}  // namespace

int emulate_unit(const double* q, double t, double* st, const double* geo, const double* cst) {
    double pw[3], Rw[9];
    int status = place_unit(q, st, geo, cst, pw, Rw);
    if (status) return status;
    double v[6] = {0, 0, 0, 0, 0, 0}, a[6] = {0, 0, 0, 0, 0, 0};
    double t0 = st[U_T];
    double h = 0.0;
    if (finite(t0)) {
        h = t - t0;
        body_twist(st + U_RW, st + U_PW, Rw, pw, h, v);
        // the twists are the means over the last two intervals: their change over the time
        // between the intervals' middles (samples at irregular times included)
        double h0 = st[U_H] > 0.0 ? st[U_H] : h;
        for (int k = 0; k < 6; ++k) a[k] = (v[k] - st[U_V + k]) / (0.5 * (h + h0));
    }
    st[U_T] = t;
    st[U_H] = h;
    for (int k = 0; k < 3; ++k) st[U_PW + k] = pw[k];
    for (int k = 0; k < 9; ++k) st[U_RW + k] = Rw[k];
    for (int k = 0; k < 6; ++k) {
        st[U_V + k] = v[k];
        st[U_A + k] = a[k];
    }
    double F[6];
    moving_wrench(cst, Rw, v, a, F);
    for (int k = 0; k < 6; ++k) st[U_F + k] = -F[k];
    return 0;
}

// --- the emulated lab's axes ------------------------------------------------------------------------

bool axes_push(double* B, size_t size, double t, const double* q) {
    int64_t cap = (static_cast<int64_t>(size) - A_T) / 8;
    int64_t n = static_cast<int64_t>(B[A_N]);
    if (n < 0 || n >= cap) throw std::invalid_argument("the axes' stream is full (grow it: _kernels.grown)");
    B[A_T + n] = t;
    for (int i = 0; i < 7; ++i) B[A_T + cap + 7 * n + i] = q[i];
    B[A_N] = static_cast<double>(n + 1);
    return n + 1 == cap;
}

void axes_stream(double* B, size_t size, double t, double extrapolate, double* u, double* r) {
    int64_t cap = (static_cast<int64_t>(size) - A_T) / 8;
    int64_t n = static_cast<int64_t>(B[A_N]);
    if (n == 0) throw std::invalid_argument("the axes have no command yet");
    const double* T = B + A_T;
    const double* Q = B + A_T + cap;
    if (t <= T[0]) {
        for (int c = 0; c < 7; ++c) {
            u[c] = Q[c];
            r[c] = 0.0;
        }
        return;
    }
    if (t >= T[n - 1]) {
        if (n > 2) n = dropped(B, size, A_T, 7, n - 2);
        if (extrapolate > 0.0 && t > T[n - 1] && n > 1) {
            bool going = t - T[n - 1] < extrapolate;  // (past that, held: no slope)
            for (int c = 0; c < 7; ++c) {
                double slope = (Q[7 * (n - 1) + c] - Q[7 * (n - 2) + c]) / (T[n - 1] - T[n - 2]);
                u[c] = Q[7 * (n - 1) + c] + slope * std::min(t - T[n - 1], extrapolate);
                r[c] = going ? slope : 0.0;
            }
        } else {
            for (int c = 0; c < 7; ++c) {
                u[c] = Q[7 * (n - 1) + c];
                r[c] = 0.0;
            }
        }
        return;
    }
    int64_t j = n - 1;
    while (T[j - 1] > t) --j;
    if (j > 4) {
        n = dropped(B, size, A_T, 7, j - 2);
        j = 2;
    }
    double t0 = T[j - 1], t1 = T[j];
    for (int c = 0; c < 7; ++c) {
        double slope = (Q[7 * j + c] - Q[7 * (j - 1) + c]) / (t1 - t0);
        u[c] = Q[7 * (j - 1) + c] + slope * (t - t0);
        r[c] = slope;
    }
}

namespace {

// the stream's command at t into u as axes_stream, reading only (it drops nothing)
void stream_value(const double* B, size_t size, double t, double extrapolate, double* u) {
    int64_t cap = (static_cast<int64_t>(size) - A_T) / 8;
    int64_t n = static_cast<int64_t>(B[A_N]);
    const double* T = B + A_T;
    const double* Q = B + A_T + cap;
    if (t <= T[0]) {
        for (int c = 0; c < 7; ++c) u[c] = Q[c];
        return;
    }
    if (t >= T[n - 1]) {
        double run = (extrapolate > 0.0 && n > 1) ? std::min(t - T[n - 1], extrapolate) : 0.0;
        for (int c = 0; c < 7; ++c) {
            double slope = run > 0.0 ? (Q[7 * (n - 1) + c] - Q[7 * (n - 2) + c]) / (T[n - 1] - T[n - 2]) : 0.0;
            u[c] = Q[7 * (n - 1) + c] + slope * run;
        }
        return;
    }
    int64_t j = n - 1;
    while (T[j - 1] > t) --j;
    double s = (t - T[j - 1]) / (T[j] - T[j - 1]);
    for (int c = 0; c < 7; ++c) u[c] = Q[7 * (j - 1) + c] + s * (Q[7 * j + c] - Q[7 * (j - 1) + c]);
}

double next_target(const double* B, double t) {
    int64_t n = static_cast<int64_t>(B[A_N]);
    for (int64_t i = 0; i < n; ++i)
        if (B[A_T + i] > t) return B[A_T + i];
    return INF;
}

// the speed of axis c's servo output, input u now
inline double servo_rate(const double* B, int c, double u, double lag, double omega) {
    if (omega > 0.0) return B[A_S + 3 * c + 2];
    return (u - B[A_S + 3 * c]) / lag;
}

}  // namespace

void axes_reached(double* B, size_t size, double t, const double* servo, double extrapolate, const double* acc,
                  bool use_acc, double* out) {
    double u[7], r[7];
    double* y = B + A_Y;
    bool any = false;
    for (int c = 0; c < 7; ++c) any = any || !servo_none(servo + 3 * c);
    if (!any) {
        axes_stream(B, size, t, extrapolate, u, r);
        y = u;
    } else if (B[A_YV] == 0.0) {
        axes_stream(B, size, t - 1e-3, extrapolate, u, r);  // the slope that led here (the stream's, before t)
        double before[7];
        std::copy(u, u + 7, before);
        axes_stream(B, size, t, extrapolate, u, r);
        double z[3];
        for (int c = 0; c < 7; ++c) {
            const double* s = servo + 3 * c;
            servo_steady(s[SERVO_LAG], s[SERVO_OMEGA], s[SERVO_ZETA], (u[c] - before[c]) / 1e-3, z);
            B[A_S + 3 * c] = u[c] + z[0];
            B[A_S + 3 * c + 1] = u[c] + z[1];
            B[A_S + 3 * c + 2] = z[2];
            y[c] = u[c] + servo_output(s[SERVO_OMEGA], z);
        }
        B[A_YV] = 1.0;
        B[A_TY] = t;
    } else {
        if (B[A_TY] < t) {
            // segment by segment of the stream between the last time and t, each of constant slope
            // (before axes_stream drops the targets that t has passed); each axis through its own servo
            double t0 = B[A_TY];
            double u0[7], u1[7], z[4], zz[4];
            stream_value(B, size, t0, extrapolate, u0);
            while (t0 < t) {
                double t1 = std::min(next_target(B, t0), t);
                stream_value(B, size, t1, extrapolate, u1);
                double h = t1 - t0;
                const double* M = nullptr;
                for (int c = 0; c < 7; ++c) {
                    const double* s = servo + 3 * c;
                    int at = A_S + 3 * c;
                    if (servo_none(s)) {
                        B[at] = B[at + 1] = y[c] = u1[c];
                        B[at + 2] = 0.0;
                        u0[c] = u1[c];
                        M = nullptr;
                        continue;
                    }
                    M = axis_step(B, A_MC, servo, c, h, M);
                    z[0] = B[at] - u0[c];
                    z[1] = B[at + 1] - u0[c];
                    z[2] = B[at + 2];
                    z[3] = (u1[c] - u0[c]) / h;
                    mv4(M, z, zz);
                    B[at] = u1[c] + zz[0];
                    B[at + 1] = u1[c] + zz[1];
                    B[at + 2] = zz[2];
                    y[c] = u1[c] + servo_output(s[SERVO_OMEGA], zz);
                    u0[c] = u1[c];
                }
                t0 = t1;
            }
            B[A_TY] = t;
        }
        axes_stream(B, size, t, extrapolate, u, r);
    }
    if (!use_acc) {
        for (int c = 0; c < 7; ++c) out[c] = y[c];
        return;
    }
    double* ql = B + A_QL;
    double* vl = B + A_VL;
    if (B[A_LV] == 0.0 || t <= B[A_TL]) {
        for (int c = 0; c < 7; ++c) {
            ql[c] = y[c];
            vl[c] = 0.0;
            out[c] = y[c];
        }
        B[A_LV] = 1.0;
        B[A_TL] = t;
        return;
    }
    double h = t - B[A_TL];
    for (int c = 0; c < 7; ++c) {
        const double* s = servo + 3 * c;
        double ry = servo_none(s) ? r[c] : servo_rate(B, c, u[c], s[SERVO_LAG], s[SERVO_OMEGA]);
        double e = y[c] - ql[c] - ry * h;
        double a = acc[c];
        double v = ry + std::copysign(std::min(std::fabs(e) / h, std::sqrt(a * std::fabs(e))), e);
        vl[c] = vl[c] + std::min(std::max(v - vl[c], -a * h), a * h);
        ql[c] = ql[c] + vl[c] * h;
        out[c] = ql[c];
    }
    B[A_TL] = t;
}

void servo_replay(const double* T, const double* U, size_t n, const double* S, size_t m, double delay,
                  const double* servo, double* out) {
    if (n == 0 || m == 0) return;
    double lag = servo[SERVO_LAG], omega = servo[SERVO_OMEGA], zeta = servo[SERVO_ZETA];
    bool none = lag <= 0.0 && omega <= 0.0;
    size_t j = 0;  // the first knot after the last time asked for (times increase)
    auto value = [&](double t) {
        double tt = t - delay;
        if (tt <= T[0]) return U[0];
        if (tt >= T[n - 1]) return U[n - 1];
        while (j > 0 && T[j - 1] > tt) --j;
        while (j < n && T[j] <= tt) ++j;
        return U[j - 1] + (U[j] - U[j - 1]) * (tt - T[j - 1]) / (T[j] - T[j - 1]);
    };
    auto next_knot = [&](double t) {  // the first knot time after t, on the sample's clock (compared there)
        size_t k = j > 0 ? j - 1 : 0;
        while (k < n && T[k] + delay <= t) ++k;
        return k < n ? T[k] + delay : INF;
    };
    double cache[35] = {0};
    double t0 = S[0];
    double u0 = value(t0);
    double y1 = u0, x = u0, xd = 0.0;
    if (!none) {  // at rest in the steady state of the stream's slope before the first sample
        double z[3];
        servo_steady(lag, omega, zeta, (u0 - value(t0 - 1e-3)) / 1e-3, z);
        u0 = value(t0);
        y1 = u0 + z[0];
        x = u0 + z[1];
        xd = z[2];
    }
    out[0] = none ? u0 : (omega > 0.0 ? x : y1);
    for (size_t i = 1; i < m; ++i) {
        double t1 = S[i];
        if (none) {
            out[i] = value(t1);
            t0 = t1;
            continue;
        }
        while (t0 < t1) {
            double tb = std::min(next_knot(t0), t1);
            double ub = value(tb);
            double h = tb - t0;
            const double* M = cached_step_at(cache, 0, lag, omega, zeta, h);
            double z[4] = {y1 - u0, x - u0, xd, (ub - u0) / h}, zz[4];
            mv4(M, z, zz);
            y1 = ub + zz[0];
            x = ub + zz[1];
            xd = zz[2];
            u0 = ub;
            t0 = tb;
        }
        out[i] = omega > 0.0 ? x : y1;
    }
}

void axes_replay(double* B, size_t size, const double* times, size_t n, const double* servo, double* out) {
    const double none[7] = {0, 0, 0, 0, 0, 0, 0};
    for (size_t i = 0; i < n; ++i) axes_reached(B, size, times[i], servo, 0.0, none, false, out + 7 * i);
}

// --- the emulated contact and the emulated lab's sample ----------------------------------------------

namespace {

struct Frames {
    double Rc[9], pc[3], Rt[9], pt[3], x[3], f[3], n[3];
};

// both sensors' frames {S} in {L}, the probe's tip, the face's point and its normal in {L}
void pair_frames(const double* stc, const double* stt, const double* k, Frames& F) {
    const double* RLc = stc + U_RL;
    const double* RLt = stt + U_RL;
    double y[3];
    mm3(RLc, k + K_RC, F.Rc);
    mv3(RLc, k + K_PC, y);
    for (int i = 0; i < 3; ++i) F.pc[i] = y[i] + stc[U_PL + i];
    mm3(RLt, k + K_RT, F.Rt);
    mv3(RLt, k + K_PT, y);
    for (int i = 0; i < 3; ++i) F.pt[i] = y[i] + stt[U_PL + i];
    mv3(F.Rc, k + K_TIP, y);
    for (int i = 0; i < 3; ++i) F.x[i] = y[i] + F.pc[i];
    mv3(F.Rt, k + K_FACE, y);
    for (int i = 0; i < 3; ++i) F.f[i] = y[i] + F.pt[i];
    mv3(F.Rt, k + K_N, F.n);
}

}  // namespace

double law_force(const double* law, double d, double dd, double v0) {
    if (d <= 0.0) return 0.0;
    double k = law[LAW_K], c = law[LAW_C];
    switch (static_cast<int>(law[LAW_KIND])) {
        case LAW_LINEAR:
            return std::max(0.0, k * d + c * dd);
        case LAW_STIFFENING: {
            double s = d / law[LAW_DEPTH];
            return std::max(0.0, k * d * (1.0 + s * s) + c * dd);
        }
        case LAW_FLORES: {
            double e = law[LAW_RESTITUTION];
            double dn = std::pow(d, law[LAW_EXPONENT]);
            return std::max(0.0, k * dn * (1.0 + 8.0 * (1.0 - e) / (5.0 * e) * dd / std::max(v0, FLORES_ONSET)));
        }
        default: {
            double n = law[LAW_EXPONENT];
            double dn = n == 1.5 ? d * std::sqrt(d) : std::pow(d, n);
            return std::max(0.0, dn * (k + c * dd));
        }
    }
}

void emulate_contact(double t, const double* stc, const double* stt, const double* k, double* prev, double* out) {
    Frames F;
    pair_frames(stc, stt, k, F);
    const double* nS = k + K_N;
    double fx[3] = {F.f[0] - F.x[0], F.f[1] - F.x[1], F.f[2] - F.x[2]};
    double d = dot3(fx, F.n);
    double xf[3] = {F.x[0] - F.f[0], F.x[1] - F.f[1], F.x[2] - F.f[2]};
    double local[3];
    mtv3(F.Rt, xf, local);
    double dd = 0.0, slip[3] = {0, 0, 0};
    if (prev[0] > 0.5) {
        dd = (d - prev[2]) / (t - prev[1]);
        for (int i = 0; i < 3; ++i) slip[i] = (local[i] - prev[3 + i]) / (t - prev[1]);
    }
    // the contact's onset speed (Flores's law scales its damping by it): kept while the surfaces overlap
    if (d <= 0.0)
        prev[6] = 0.0;
    else if (prev[6] <= 0.0)
        prev[6] = std::max(dd, 0.0) > 0.0 ? dd : -1.0;  // (-1: touching, at no speed)
    prev[0] = 1.0;
    prev[1] = t;
    prev[2] = d;
    for (int i = 0; i < 3; ++i) prev[3 + i] = local[i];
    for (int i = 0; i < 14; ++i) out[i] = 0.0;
    out[1] = d;
    double ln = dot3(local, nS);
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) worst = std::max(worst, std::fabs(local[i] - ln * nS[i]));
    if (worst > k[K_HALF] || d <= 0.0) return;
    double fn = law_force(k + K_LAW, d, dd, prev[6]);
    if (fn <= 0.0) return;
    double Fv[3] = {fn * F.n[0], fn * F.n[1], fn * F.n[2]};
    double mu = k[K_MU];
    if (mu > 0.0) {
        double sn = dot3(slip, nS);
        double sl_[3] = {slip[0] - sn * nS[0], slip[1] - sn * nS[1], slip[2] - sn * nS[2]}, s_t[3];
        mv3(F.Rt, sl_, s_t);
        double sl = std::sqrt(dot3(s_t, s_t));
        if (sl > 0.0) {
            double c = std::max(sl, k[K_SLIP]);
            for (int i = 0; i < 3; ++i) Fv[i] = Fv[i] - mu * fn * s_t[i] / c;
        }
    }
    out[0] = fn;
    double fS[3], r[3], xp[3];
    mtv3(F.Rc, Fv, fS);
    for (int i = 0; i < 3; ++i) out[2 + i] = fS[i];
    for (int i = 0; i < 3; ++i) xp[i] = F.x[i] - F.pc[i];
    mtv3(F.Rc, xp, r);
    cross3(r, fS, out + 5);
    mtv3(F.Rt, Fv, fS);
    for (int i = 0; i < 3; ++i) fS[i] = -fS[i];
    for (int i = 0; i < 3; ++i) out[8 + i] = fS[i];
    for (int i = 0; i < 3; ++i) xp[i] = F.x[i] - F.pt[i];
    mtv3(F.Rt, xp, r);
    cross3(r, fS, out + 11);
}

namespace {

int emulate_side(const LabSide& s, double t, const double* noise, int at, int64_t* counts) {
    double q[7];
    axes_reached(s.B, s.size, t, s.servo, s.extrapolate, s.acc, s.use_acc, q);
    int status = emulate_unit(q, t, s.st, s.geo, s.cst);
    if (status) return status;
    for (int i = 0; i < 7; ++i) q[i] += noise[at + i];
    counts_into(q, 7, s.cst + C_ZERO, s.cst + C_CPU, counts);
    return 0;
}

}  // namespace

int emulate_pair(double t, const LabSide& c, const LabSide& tg, const double* k, double* prev, bool contact,
                 double* out, const double* noise, bool noisy, const double* sd, const double* resolution,
                 const double* bias_c, const double* bias_t, int64_t* counts_c, int64_t* counts_t, double* wrench_c,
                 double* wrench_t) {
    if (emulate_side(c, t, noise, NOISE_ENCODER, counts_c)) return 1;
    if (emulate_side(tg, t, noise, NOISE_SIDE + NOISE_ENCODER, counts_t)) return 2;
    if (contact)
        emulate_contact(t, c.st, tg.st, k, prev, out);
    else
        for (int i = 0; i < 14; ++i) out[i] = 0.0;
    for (int j = 0; j < 2; ++j) {
        const double* st = j == 0 ? c.st : tg.st;
        const double* bias = j == 0 ? bias_c : bias_t;
        double* F = j == 0 ? wrench_c : wrench_t;
        for (int i = 0; i < 6; ++i) {
            double x = st[U_F + i] + out[2 + 6 * j + i] + bias[i];
            if (noisy) {
                x = x + noise[NOISE_SIDE * j + NOISE_WRENCH + i] * sd[i];
                x = std::nearbyint(x / resolution[i]) * resolution[i];
            }
            F[i] = x;
        }
    }
    return 0;
}

// --- the loop's reading of a sample -----------------------------------------------------------------

void leg_forces_unit(const double* st, const double* geo, const double* cst, const double* Rw, const double* v,
                     const double* a, const double* F_S, double* out) {
    // the plate's Newton-Euler equations give the legs' wrench RNEA_P(v, a, g) - X_SP^T F_S, and the
    // transpose of the inverse Jacobian maps the legs' forces to it
    const double* X = cst + C_XSP;
    double Wp[6], XF[6];
    body_wrench(cst + C_PLATE, Rw, v, a, cst + C_G, Wp);
    mtvn(X, 6, 6, F_S, XF);
    for (int i = 0; i < 6; ++i) Wp[i] -= XF[i];
    const double* R = st + U_R;
    double W[6];
    mv3(R, Wp, W);
    mv3(R, Wp + 3, W + 3);
    Geo gm(geo);
    double J[36], L[6], JT[36];
    inverse_jacobian(st + U_P, R, gm.base(), gm.top(), J, L);
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) JT[6 * i + j] = J[6 * j + i];
    double f[6];
    double det = solve6(JT, W, f);
    if (det == 0.0) {
        for (int i = 0; i < 6; ++i) out[i] = NAN;
        return;
    }
    for (int i = 0; i < 6; ++i) out[i] = f[i];
}

void joints_to_body(const double* st, const double* geo, const double* dq, double* out) {
    // the legs' part through the inverse Jacobian's solve (the plate's twist in {C}: origin and
    // angular velocity), the aux's as the carriage's motion; both in the plate's axes
    Geo gm(geo);
    const double* R = st + U_R;
    const double* p = st + U_P;
    double J[36], L[6], x[6];
    inverse_jacobian(p, R, gm.base(), gm.top(), J, L);
    if (solve6(J, dq + 1, x) == 0.0)
        for (int i = 0; i < 6; ++i) x[i] = 0.0;
    const double* a = gm.axis_local();
    double rate = dq[0];
    if (gm.revolute()) {
        double axp[3];
        cross3(a, p, axp);
        for (int i = 0; i < 3; ++i) {
            x[i] += axp[i] * rate;
            x[3 + i] += a[i] * rate;
        }
    } else {
        // the carriage slides along Mrot a in {0}, which is a in {C}'s axes
        for (int i = 0; i < 3; ++i) x[i] += a[i] * rate;
    }
    mtv3(R, x, out);
    mtv3(R, x + 3, out + 3);
}

int sense_unit(const double* q, double* st, const double* geo, const double* cst, const double* F_S, const double* v0,
               const double* a0, const double* bias, const double* com_S, const double* R_B, double* out,
               size_t n_out, const double* joint_motion) {
    double pw[3], Rw[9];
    int status = place_unit(q, st, geo, cst, pw, Rw);
    if (status) return status;
    for (int k = 0; k < 3; ++k) st[U_PW + k] = pw[k];
    for (int k = 0; k < 9; ++k) st[U_RW + k] = Rw[k];
    double v[6], a[6];
    for (int i = 0; i < 6; ++i) {
        v[i] = v0[i];
        a[i] = a0[i];
    }
    if (joint_motion != nullptr) {  // each joint's servo deviation, mapped onto the plate's body motion
        double dv[6], da[6];
        joints_to_body(st, geo, joint_motion, dv);
        joints_to_body(st, geo, joint_motion + 7, da);
        for (int i = 0; i < 6; ++i) {
            v[i] += dv[i];
            a[i] += da[i];
        }
    }
    double Fd[6];
    moving_wrench(cst, Rw, v, a, Fd);
    for (int i = 0; i < 6; ++i) out[i] = F_S[i] + Fd[i] - bias[i];
    double cf[3], tau[3];
    cross3(com_S, out, cf);
    for (int i = 0; i < 3; ++i) tau[i] = out[3 + i] - cf[i];
    double y[3];
    mv3(R_B, out, y);
    mv3(R_B, tau, out + 9);
    for (int i = 0; i < 3; ++i) out[6 + i] = y[i];
    if (n_out >= 18) {
        double F[6];
        for (int i = 0; i < 6; ++i) F[i] = F_S[i] - bias[i];
        leg_forces_unit(st, geo, cst, Rw, v, a, F, out + 12);
    }
    return 0;
}

int sense_side(const SenseSide& s, double t, double dt) {
    double q[7], m[MOTION_SIZE];
    from_counts(s.counts, 7, s.cst + C_ZERO, s.cst + C_CPU, q);
    cmd_motion(s.B, s.size, t, dt, m);
    return sense_unit(q, s.st, s.geo, s.cst, s.F_S, m, m + 6, s.bias, s.com, s.R_B, s.out, s.n_out,
                      any_servo_of(s.B) ? m + 12 : nullptr);
}

void measure_pair(const double* stc, const double* stt, const double* Fc, const double* Ft, const double* k,
                  double* out) {
    Frames F;
    pair_frames(stc, stt, k, F);
    double fx[3] = {F.f[0] - F.x[0], F.f[1] - F.x[1], F.f[2] - F.x[2]};
    out[0] = dot3(fx, F.n);
    double a[3], b[3];
    mv3(F.Rc, Fc, a);
    mv3(F.Rt, Ft, b);
    out[1] = 0.5 * (dot3(a, F.n) - dot3(b, F.n));
    for (int i = 0; i < 3; ++i) out[2 + i] = F.n[i];
}

int sense_pair(const SenseSide& c, const SenseSide& tg, double t, double dt, const double* k, double* m) {
    if (sense_side(c, t, dt)) return 1;
    if (sense_side(tg, t, dt)) return 2;
    measure_pair(c.st, tg.st, c.out, tg.out, k, m);
    return 0;
}

bool sample_ok(const double* w, size_t nw, const double* fb, const double* lo, const double* hi, size_t nfb) {
    for (size_t i = 0; i < nw; ++i)
        if (!finite(w[i])) return false;
    for (size_t i = 0; i < nfb; ++i) {
        double x = fb[i];
        if (!(x >= lo[i] && x <= hi[i])) return false;  // (false for NaN)
    }
    return true;
}

void log_attitudes(double* row, int64_t at, const double* Ra, const double* La, const double* Iia, const double* Rb,
                   const double* Lb, const double* Iib) {
    double q[4], w[3];
    for (int j = 0; j < 2; ++j) {
        const double* R = j == 0 ? Ra : Rb;
        const double* L = j == 0 ? La : Lb;
        const double* Iinv = j == 0 ? Iia : Iib;
        quaternion_wxyz(R, q);
        int64_t k = at + 7 * j;
        for (int i = 0; i < 4; ++i) row[k + i] = q[i];
        omega3(R, Iinv, L, w);
        row[k + 4] = w[0];
        row[k + 5] = w[1];
        row[k + 6] = w[2];
    }
}

void log_pair(double* row, const Body& a, const Body& b, int64_t at_energy) {
    for (int i = 0; i < 3; ++i) {
        row[1 + i] = a.c[i];
        row[4 + i] = a.v[i];
        row[7 + i] = b.c[i];
        row[10 + i] = b.v[i];
    }
    row[at_energy] = body_energy(a.mass, a.v, a.R, a.Iinv, a.L) + body_energy(b.mass, b.v, b.R, b.Iinv, b.L);
}

void ls_accumulate(double* A, double* y, double d, double dd, double f) {
    const double phi[3] = {d, dd, 1.0};
    for (int i = 0; i < 3; ++i) {
        y[i] += phi[i] * f;
        for (int j = 0; j < 3; ++j) A[3 * i + j] += phi[i] * phi[j];
    }
}

}  // namespace rss
