#include "zerog.hpp"

#include <cmath>

#include "linalg.hpp"

namespace rss {

namespace {

// the body twist and its derivative from the fit's [value, first, second derivative] (3 x 7)
void body_one(const double* d, double* v_out, double* a_out) {
    const double* p1 = d + 7;
    const double* p2 = d + 14;
    const double* q = d + 3;
    const double* q1 = d + 7 + 3;
    const double* q2 = d + 14 + 3;
    double w = q[0];
    const double* x = q + 1;
    double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    double c1[3], c2[3], om[3], al[3];
    cross3(x, q1 + 1, c1);
    cross3(x, q2 + 1, c2);
    for (int k = 0; k < 3; ++k) {
        om[k] = 2.0 * (w * q1[1 + k] - q1[0] * x[k] - c1[k]) / n2;
        al[k] = 2.0 * (w * q2[1 + k] - q2[0] * x[k] - c2[k]) / n2;
    }
    double s = 1.0 / std::sqrt(n2);
    double qw = q[0] * s, qx = q[1] * s, qy = q[2] * s, qz = q[3] * s;
    const double R[9] = {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw),
                         2 * (qx * qy + qz * qw),     1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
                         2 * (qx * qz - qy * qw),     2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)};
    double v[3], a[3], ov[3];
    mtv3(R, p1, v);
    mtv3(R, p2, a);
    cross3(om, v, ov);
    for (int k = 0; k < 3; ++k) {
        v_out[k] = v[k];
        v_out[3 + k] = om[k];
        a_out[k] = a[k] - ov[k];
        a_out[3 + k] = al[k];
    }
}

}  // namespace

void stream_step(double* buf, size_t n, const double* W, long count, const double* p, const double* q,
                 const double* q_ps, const double* X, double* vs, double* as, double* qs) {
    for (size_t i = 0; i + 1 < n; ++i)
        for (int j = 0; j < 7; ++j) buf[7 * i + j] = buf[7 * (i + 1) + j];
    double s = 1.0;
    const double* last = buf + 7 * (n - 2);
    if (count > 0 && q[0] * last[3] + q[1] * last[4] + q[2] * last[5] + q[3] * last[6] < 0) s = -1.0;
    for (int j = 0; j < 3; ++j) buf[7 * (n - 1) + j] = p[j];
    for (int j = 0; j < 4; ++j) buf[7 * (n - 1) + 3 + j] = s * q[j];
    double v[6] = {0, 0, 0, 0, 0, 0}, a[6] = {0, 0, 0, 0, 0, 0};
    if (static_cast<size_t>(count + 1) >= n) {
        double d[21];
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 7; ++j) {
                double acc = 0.0;
                for (size_t i = 0; i < n; ++i) acc += W[n * k + i] * buf[7 * i + j];
                d[7 * k + j] = acc;
            }
        body_one(d, v, a);
    }
    mvn(X, 6, 6, v, vs);
    mvn(X, 6, 6, a, as);
    // q_S = q (x) q_ps, both [w, x, y, z]
    double w1 = q[0], x1 = q[1], y1 = q[2], z1 = q[3];
    double w2 = q_ps[0], x2 = q_ps[1], y2 = q_ps[2], z2 = q_ps[3];
    qs[0] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2;
    qs[1] = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2;
    qs[2] = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2;
    qs[3] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2;
}

}  // namespace rss

#include "simulator.hpp"

namespace rss {

int stream_compensate(double* buf, size_t n, const double* W, long count, const double* p, size_t np_,
                      const double* q, size_t nq, const double* F_S, size_t nf, const double* q_ps, const double* X,
                      const double* pi, const double* g, const double* bias, double tol,
                      double* out) {
    if (np_ != 3 || nq != 4 || nf != 6) return 1;
    for (int i = 0; i < 3; ++i)
        if (!finite(p[i])) return 1;
    for (int i = 0; i < 4; ++i)
        if (!finite(q[i])) return 1;
    for (int i = 0; i < 6; ++i)
        if (!finite(F_S[i])) return 1;
    double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(std::fabs(norm - 1.0) <= tol)) return 1;
    double vs[6], as[6], qs[4];
    stream_step(buf, n, W, count, p, q, q_ps, X, vs, as, qs);
    // R_0S from the sensor's quaternion, as Pinocchio's configuration of the one body ([x, y, z, w])
    double s = 1.0 / std::sqrt(qs[0] * qs[0] + qs[1] * qs[1] + qs[2] * qs[2] + qs[3] * qs[3]);
    double qx = qs[0] * s, qy = qs[1] * s, qz = qs[2] * s, qw = qs[3] * s;
    const double R[9] = {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw),
                         2 * (qx * qy + qz * qw),     1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
                         2 * (qx * qz - qy * qw),     2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)};
    double Wd[6];
    body_wrench(pi, R, vs, as, g, Wd);
    for (int i = 0; i < 6; ++i) out[i] = F_S[i] + Wd[i] - bias[i];
    return 0;
}

}  // namespace rss

namespace rss {

void regressor_batch(const double* v, const double* a, size_t n, double* Y) {
    // f = m abar + alpha x h + w x (w x h), tau = I_O alpha + w x I_O w + h x abar, with
    // abar = a_lin + w x v_lin, h = m c and I_O the inertia about the origin
    for (size_t k = 0; k < n; ++k) {
        const double* vl = v + 6 * k;
        const double* w = vl + 3;
        const double* al = a + 6 * k;
        const double* alpha = al + 3;
        double* y = Y + 60 * k;
        for (int i = 0; i < 60; ++i) y[i] = 0.0;
        double wv[3], abar[3];
        cross3(w, vl, wv);
        for (int i = 0; i < 3; ++i) abar[i] = al[i] + wv[i];
        const double Sw[9] = {0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0};
        const double Sa[9] = {0.0, -alpha[2], alpha[1], alpha[2], 0.0, -alpha[0], -alpha[1], alpha[0], 0.0};
        const double Sb[9] = {0.0, -abar[2], abar[1], abar[2], 0.0, -abar[0], -abar[1], abar[0], 0.0};
        // L(x) w_I = I x for the inertia's six entries [xx, xy, yy, xz, yz, zz]
        const double Lw[18] = {w[0], w[1], 0.0, w[2], 0.0, 0.0, 0.0, w[0], w[1], 0.0, w[2], 0.0,
                               0.0, 0.0, 0.0, w[0], w[1], w[2]};
        const double La[18] = {alpha[0], alpha[1], 0.0, alpha[2], 0.0, 0.0, 0.0, alpha[0], alpha[1], 0.0, alpha[2], 0.0,
                               0.0, 0.0, 0.0, alpha[0], alpha[1], alpha[2]};
        for (int i = 0; i < 3; ++i) {
            y[10 * i] = abar[i];
            for (int j = 0; j < 3; ++j) {
                double ww = 0.0;
                for (int q = 0; q < 3; ++q) ww += Sw[3 * i + q] * Sw[3 * q + j];
                y[10 * i + 1 + j] = Sa[3 * i + j] + ww;
                y[10 * (3 + i) + 1 + j] = -Sb[3 * i + j];
            }
            for (int j = 0; j < 6; ++j) {
                double wl = 0.0;
                for (int q = 0; q < 3; ++q) wl += Sw[3 * i + q] * Lw[6 * q + j];
                y[10 * (3 + i) + 4 + j] = La[6 * i + j] + wl;
            }
        }
    }
}

}  // namespace rss
