// The zero-g side's streaming estimate of a plate's body motion from its sampled poses.
#pragma once

#include <cstddef>

namespace rss {

// shift the newest sample (p, q = [w, x, y, z]) into buf (n x 7), fit the window's polynomial (weights
// W, 3 x n), and give the body motion of {S} through the motion transform X (6 x 6) and the
// orientation of {S} as Pinocchio's [x, y, z, w] (q composed with q_ps)
void stream_step(double* buf, size_t n, const double* W, long count, const double* p, const double* q,
                 const double* q_ps, const double* X, double* vs, double* as, double* qs);

}  // namespace rss
