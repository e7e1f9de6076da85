// Small dense algebra on row-major arrays of fixed size: 3-vectors, 3x3 and 6x6 matrices. Each is a
// few dozen flops, so a loop here beats any call into BLAS or LAPACK.
#pragma once

#include <cmath>
#include <cstdint>

namespace rss {

constexpr double INF = HUGE_VAL;
constexpr double PI = 3.14159265358979323846;

inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

inline void cross3(const double* a, const double* b, double* y) {
    double y0 = a[1] * b[2] - a[2] * b[1], y1 = a[2] * b[0] - a[0] * b[2], y2 = a[0] * b[1] - a[1] * b[0];
    y[0] = y0;
    y[1] = y1;
    y[2] = y2;
}

// y = A x for a 3x3 A (y may not alias x)
inline void mv3(const double* A, const double* x, double* y) {
    for (int i = 0; i < 3; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 3; ++j) acc += A[3 * i + j] * x[j];
        y[i] = acc;
    }
}

// y = A^T x
inline void mtv3(const double* A, const double* x, double* y) {
    for (int i = 0; i < 3; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 3; ++j) acc += A[3 * j + i] * x[j];
        y[i] = acc;
    }
}

// C = A B
inline void mm3(const double* A, const double* B, double* C) {
    double T[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 3; ++i)
        for (int q = 0; q < 3; ++q) {
            double a = A[3 * i + q];
            for (int j = 0; j < 3; ++j) T[3 * i + j] += a * B[3 * q + j];
        }
    for (int k = 0; k < 9; ++k) C[k] = T[k];
}

// C = A B^T
inline void mmt3(const double* A, const double* B, double* C) {
    double T[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 3; ++i)
        for (int q = 0; q < 3; ++q) {
            double a = A[3 * i + q];
            for (int j = 0; j < 3; ++j) T[3 * i + j] += a * B[3 * j + q];
        }
    for (int k = 0; k < 9; ++k) C[k] = T[k];
}

// C = A^T B
inline void mtm3(const double* A, const double* B, double* C) {
    double T[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 3; ++i)
        for (int q = 0; q < 3; ++q) {
            double a = A[3 * q + i];
            for (int j = 0; j < 3; ++j) T[3 * i + j] += a * B[3 * q + j];
        }
    for (int k = 0; k < 9; ++k) C[k] = T[k];
}

// y = A x for an n x m row-major A
inline void mvn(const double* A, int n, int m, const double* x, double* y) {
    for (int i = 0; i < n; ++i) {
        double acc = 0.0;
        for (int j = 0; j < m; ++j) acc += A[m * i + j] * x[j];
        y[i] = acc;
    }
}

// y = A^T x for an n x m row-major A (y of length m)
inline void mtvn(const double* A, int n, int m, const double* x, double* y) {
    for (int j = 0; j < m; ++j) {
        double acc = 0.0;
        for (int i = 0; i < n; ++i) acc += A[m * i + j] * x[i];
        y[j] = acc;
    }
}

// Python's floating modulo: the result has the sign of the divisor
inline double pymod(double a, double m) {
    double r = std::fmod(a, m);
    if (r != 0.0 && ((r < 0.0) != (m < 0.0))) r += m;
    return r;
}

inline int64_t pymod_int(int64_t a, int64_t m) {
    int64_t r = a % m;
    if (r != 0 && ((r < 0) != (m < 0))) r += m;
    return r;
}

inline bool finite(double x) { return std::isfinite(x); }

// exp([w]) R by Rodrigues' formula into out (out may alias R)
inline void exp_so3_left(double w0, double w1, double w2, const double* R, double* out) {
    double th2 = w0 * w0 + w1 * w1 + w2 * w2;
    double a, b;
    if (th2 < 1e-16) {
        a = 1.0;
        b = 0.5;
    } else {
        double th = std::sqrt(th2);
        a = std::sin(th) / th;
        b = (1.0 - std::cos(th)) / th2;
    }
    double d = 1.0 - b * th2;
    double w[3] = {w0, w1, w2};
    double E[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) E[3 * i + j] = b * w[i] * w[j] + (i == j ? d : 0.0);
    E[1] -= a * w2;
    E[2] += a * w1;
    E[3] += a * w2;
    E[5] -= a * w0;
    E[6] -= a * w1;
    E[7] += a * w0;
    double T[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double acc = 0.0;
            for (int q = 0; q < 3; ++q) acc += E[3 * i + q] * R[3 * q + j];
            T[3 * i + j] = acc;
        }
    for (int k = 0; k < 9; ++k) out[k] = T[k];
}

// J x = r for a 6x6 J by Gaussian elimination with partial pivoting; returns det J (x is
// meaningless when it is zero)
inline double solve6(const double* J, const double* r, double* x) {
    double A[36];
    for (int k = 0; k < 36; ++k) A[k] = J[k];
    for (int k = 0; k < 6; ++k) x[k] = r[k];
    double det = 1.0;
    for (int c = 0; c < 6; ++c) {
        int piv = c;
        double big = std::fabs(A[6 * c + c]);
        for (int i = c + 1; i < 6; ++i)
            if (std::fabs(A[6 * i + c]) > big) {
                big = std::fabs(A[6 * i + c]);
                piv = i;
            }
        if (piv != c) {
            det = -det;
            for (int k = 0; k < 6; ++k) {
                double t = A[6 * c + k];
                A[6 * c + k] = A[6 * piv + k];
                A[6 * piv + k] = t;
            }
            double t = x[c];
            x[c] = x[piv];
            x[piv] = t;
        }
        double d = A[6 * c + c];
        det *= d;
        if (d == 0.0) return 0.0;
        for (int i = c + 1; i < 6; ++i) {
            double f = A[6 * i + c] / d;
            if (f != 0.0) {
                for (int k = c + 1; k < 6; ++k) A[6 * i + k] -= f * A[6 * c + k];
                x[i] -= f * x[c];
            }
        }
    }
    for (int c = 5; c >= 0; --c) {
        double acc = x[c];
        for (int k = c + 1; k < 6; ++k) acc -= A[6 * c + k] * x[k];
        x[c] = acc / A[6 * c + c];
    }
    return det;
}

// the rotation vector of R (|w| <= pi), accurate at small angles (atan2) and near pi (the
// symmetric part)
inline void log3(const double* R, double* w) {
    double vx = R[7] - R[5], vy = R[2] - R[6], vz = R[3] - R[1];
    double s2 = std::sqrt(vx * vx + vy * vy + vz * vz);  // 2 sin(th)
    double c = 0.5 * (R[0] + R[4] + R[8] - 1.0);
    double th = std::atan2(0.5 * s2, c);
    if (th < 1e-4) {
        double f = 0.5 * (1.0 + th * th / 6.0);  // th / (2 sin th)
        w[0] = f * vx;
        w[1] = f * vy;
        w[2] = f * vz;
    } else if (th < PI - 1e-3) {
        double f = th / s2;
        w[0] = f * vx;
        w[1] = f * vy;
        w[2] = f * vz;
    } else {  // R + R^T = 2 c I + 2 (1 - c) k k^T: the axis from the largest diagonal, its sign from v
        double oc = 1.0 - c;
        int i = 0;
        if (R[4] > R[4 * i]) i = 1;
        if (R[8] > R[4 * i]) i = 2;
        double k[3];
        k[i] = std::sqrt(std::fmax(0.0, (R[4 * i] - c) / oc));
        for (int j = 0; j < 3; ++j)
            if (j != i) k[j] = 0.5 * (R[3 * i + j] + R[3 * j + i]) / (oc * k[i]);
        double n = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
        if (k[0] * vx + k[1] * vy + k[2] * vz < 0.0) n = -n;
        w[0] = th * k[0] / n;
        w[1] = th * k[1] / n;
        w[2] = th * k[2] / n;
    }
}

// [v; w] of the SE(3) logarithm of (R, p), as pinocchio.log6
inline void log6(const double* R, const double* p, double* out) {
    double w[3];
    log3(R, w);
    double th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    double alpha;
    if (th2 < 1e-8) {
        alpha = 1.0 / 12.0 + th2 / 720.0;
    } else {
        double th = std::sqrt(th2);
        alpha = (1.0 - th * std::sin(th) / (2.0 * (1.0 - std::cos(th)))) / th2;
    }
    double wp0 = w[1] * p[2] - w[2] * p[1], wp1 = w[2] * p[0] - w[0] * p[2], wp2 = w[0] * p[1] - w[1] * p[0];
    double ww0 = w[1] * wp2 - w[2] * wp1, ww1 = w[2] * wp0 - w[0] * wp2, ww2 = w[0] * wp1 - w[1] * wp0;
    out[0] = p[0] - 0.5 * wp0 + alpha * ww0;
    out[1] = p[1] - 0.5 * wp1 + alpha * ww1;
    out[2] = p[2] - 0.5 * wp2 + alpha * ww2;
    out[3] = w[0];
    out[4] = w[1];
    out[5] = w[2];
}

// the constant body twist that carries (R0, p0) to (R1, p1) in h: log6(T0^-1 T1) / h
inline void body_twist(const double* R0, const double* p0, const double* R1, const double* p1, double h,
                       double* out) {
    double R[9], d[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]}, p[3];
    mtm3(R0, R1, R);
    mtv3(R0, d, p);
    log6(R, p, out);
    for (int i = 0; i < 6; ++i) out[i] /= h;
}

// exp(A) of an n x n matrix (n <= 4): a Taylor series of order 18 at a norm scaled below 1/2,
// squared back (its truncation error is below 1e-20 of the scaled norm)
inline void expm_small(const double* A, int n, double* E) {
    double norm = 0.0;
    for (int i = 0; i < n; ++i) {
        double row = 0.0;
        for (int j = 0; j < n; ++j) row += std::fabs(A[n * i + j]);
        norm = std::fmax(norm, row);
    }
    int squarings = 0;
    while (norm > 0.5) {
        norm *= 0.5;
        squarings += 1;
    }
    double scale = std::ldexp(1.0, squarings);
    double X[16], term[16], T[16];
    for (int k = 0; k < n * n; ++k) {
        X[k] = A[k] / scale;
        E[k] = term[k] = (k % (n + 1) == 0) ? 1.0 : 0.0;
    }
    for (int k = 1; k < 19; ++k) {
        for (int i = 0; i < n * n; ++i) T[i] = 0.0;
        for (int i = 0; i < n; ++i)
            for (int q = 0; q < n; ++q) {
                double a = term[n * i + q];
                for (int j = 0; j < n; ++j) T[n * i + j] += a * X[n * q + j];
            }
        for (int i = 0; i < n * n; ++i) {
            term[i] = T[i] / k;
            E[i] = E[i] + term[i];
        }
    }
    for (int s = 0; s < squarings; ++s) {
        for (int i = 0; i < n * n; ++i) T[i] = 0.0;
        for (int i = 0; i < n; ++i)
            for (int q = 0; q < n; ++q) {
                double a = E[n * i + q];
                for (int j = 0; j < n; ++j) T[n * i + j] += a * E[n * q + j];
            }
        for (int i = 0; i < n * n; ++i) E[i] = T[i];
    }
}

// the unit quaternion [w, x, y, z] of R, w >= 0 (Shepperd's method: the largest square first)
inline void quaternion_wxyz(const double* R, double* out) {
    double tr = R[0] + R[4] + R[8];
    double w, x, y, z;
    if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
        double r = std::sqrt(1.0 + tr), h = 0.5 / r;
        w = 0.5 * r;
        x = (R[7] - R[5]) * h;
        y = (R[2] - R[6]) * h;
        z = (R[3] - R[1]) * h;
    } else if (R[0] >= R[4] && R[0] >= R[8]) {
        double r = std::sqrt(1.0 + R[0] - R[4] - R[8]), h = 0.5 / r;
        w = (R[7] - R[5]) * h;
        x = 0.5 * r;
        y = (R[1] + R[3]) * h;
        z = (R[2] + R[6]) * h;
    } else if (R[4] >= R[8]) {
        double r = std::sqrt(1.0 + R[4] - R[0] - R[8]), h = 0.5 / r;
        w = (R[2] - R[6]) * h;
        x = (R[1] + R[3]) * h;
        y = 0.5 * r;
        z = (R[5] + R[7]) * h;
    } else {
        double r = std::sqrt(1.0 + R[8] - R[0] - R[4]), h = 0.5 / r;
        w = (R[3] - R[1]) * h;
        x = (R[2] + R[6]) * h;
        y = (R[5] + R[7]) * h;
        z = 0.5 * r;
    }
    double sign = w < 0.0 ? -1.0 : 1.0;
    out[0] = sign * w;
    out[1] = sign * x;
    out[2] = sign * y;
    out[3] = sign * z;
}

// the minimum-norm least-squares solution of A x = y for a symmetric n x n A (n <= 8), through
// its eigen-decomposition by cyclic Jacobi rotations; eigenvalues below rcond times the largest
// dropped (numpy.linalg.lstsq's rule: the singular values are the eigenvalues' moduli)
void sym_lstsq(const double* A, const double* y, int n, double rcond, double* x);

}  // namespace rss
