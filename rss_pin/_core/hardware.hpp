// The lab runtime's command gate and streams: limits, encoder counts, the ring of the last commands
// and the following error against it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "linalg.hpp"

namespace rss {

// encoder counts of positions q: rint(zero + per_unit q)
inline void counts_into(const double* q, size_t n, const double* zero, const double* per_unit, int64_t* out) {
    for (size_t i = 0; i < n; ++i) out[i] = static_cast<int64_t>(std::nearbyint(zero[i] + per_unit[i] * q[i]));
}

// positions of encoder counts c: (c - zero) / per_unit
inline void from_counts(const double* c, size_t n, const double* zero, const double* per_unit, double* out) {
    for (size_t i = 0; i < n; ++i) out[i] = (c[i] - zero[i]) / per_unit[i];
}

int64_t first_outside(const double* x, size_t n, const double* lo, const double* hi, double tol);
int64_t gate_counts(const double* x, size_t n, const double* lo, const double* hi, double tol, const double* zero,
                    const double* per_unit, int64_t* counts);
bool motion_ok(const double* q, size_t n, const double* q_prev, const double* v_prev, double dt, const double* vlim,
               const double* alim, const double* lo, const double* hi);
// (max |q - want|, the first index beyond limit or -1)
double following_error(const double* q, size_t n, const double* want, const double* limit, int64_t* k);
void stream_accept(const double* q, size_t n, double due, double dt, double* sq, double* sv, double* sa,
                   const double* zero, const double* per_unit, int64_t* counts, double* ht, double* hq, size_t N,
                   int64_t* ring);
bool stream_at(double t, const double* ht, const double* hq, size_t N, size_t width, const int64_t* ring,
               double* out);
int64_t first_at_range(const double* w, size_t n, const double* tol);

}  // namespace rss
