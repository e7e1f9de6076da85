#include "hardware.hpp"

namespace rss {

int64_t first_outside(const double* x, size_t n, const double* lo, const double* hi, double tol) {
    for (size_t i = 0; i < n; ++i)
        if (!(x[i] >= lo[i] - tol && x[i] <= hi[i] + tol)) return static_cast<int64_t>(i);
    return -1;
}

int64_t gate_counts(const double* x, size_t n, const double* lo, const double* hi, double tol, const double* zero,
                    const double* per_unit, int64_t* counts) {
    int64_t k = first_outside(x, n, lo, hi, tol);
    if (k < 0) counts_into(x, n, zero, per_unit, counts);
    return k;
}

bool motion_ok(const double* q, size_t n, const double* q_prev, const double* v_prev, double dt, const double* vlim,
               const double* alim, const double* lo, const double* hi) {
    for (size_t i = 0; i < n; ++i) {
        double v = (q[i] - q_prev[i]) / dt;
        double a = (v - v_prev[i]) / dt;
        if (!(std::fabs(v) <= vlim[i] && std::fabs(a) <= alim[i] && q[i] >= lo[i] && q[i] <= hi[i])) return false;
    }
    return true;
}

double following_error(const double* q, size_t n, const double* want, const double* limit, int64_t* k) {
    double worst = 0.0;
    *k = -1;
    for (size_t i = 0; i < n; ++i) {
        double e = std::fabs(q[i] - want[i]);
        if (e > worst) worst = e;
        if (*k < 0 && e > limit[i]) *k = static_cast<int64_t>(i);
    }
    return worst;
}

void stream_accept(const double* q, size_t n, double due, double dt, double* sq, double* sv, double* sa,
                   const double* zero, const double* per_unit, int64_t* counts, double* ht, double* hq, size_t N,
                   int64_t* ring) {
    for (size_t i = 0; i < n; ++i) {
        double v = (q[i] - sq[i]) / dt;
        sa[i] = (v - sv[i]) / dt;
        sv[i] = v;
        sq[i] = q[i];
    }
    counts_into(q, n, zero, per_unit, counts);
    int64_t j = ring[1];
    ht[j] = due;
    for (size_t i = 0; i < n; ++i) hq[n * j + i] = q[i];
    ring[1] = (j + 1) % static_cast<int64_t>(N);
    ring[0] = ring[0] + 1 < static_cast<int64_t>(N) ? ring[0] + 1 : static_cast<int64_t>(N);
}

bool stream_at(double t, const double* ht, const double* hq, size_t N_, size_t width, const int64_t* ring,
               double* out) {
    int64_t n = ring[0], N = static_cast<int64_t>(N_);
    int64_t first = pymod_int(ring[1] - n, N);
    if (n == 0 || t < ht[first]) return false;
    for (int64_t k = n - 1; k >= 0; --k) {
        int64_t j = (first + k) % N;
        if (ht[j] <= t) {
            if (k == n - 1) {
                for (size_t i = 0; i < width; ++i) out[i] = hq[width * j + i];
            } else {
                int64_t j1 = (j + 1) % N;
                double dt_ = t - ht[j], span = ht[j1] - ht[j];
                for (size_t i = 0; i < width; ++i)
                    out[i] = hq[width * j + i] + (hq[width * j1 + i] - hq[width * j + i]) * dt_ / span;
            }
            return true;
        }
    }
    return false;
}

int64_t first_at_range(const double* w, size_t n, const double* tol) {
    for (size_t i = 0; i < n; ++i)
        if (!(std::fabs(w[i]) < tol[i])) return static_cast<int64_t>(i);
    return -1;
}

}  // namespace rss
