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

namespace rss {

// StreamingCompensator.update in one call: p (3), q (4) and F_S (6) checked finite and q a unit
// quaternion (to tol); the stream step, then F_ext = F_S + the wrench that moves the hardware of
// dynamic parameters pi at {S} (its orientation q (x) q_ps) - bias. Returns 0, or 1 if an input is refused
// (nothing then changes: the window is shifted only for a sample taken)
int stream_compensate(double* buf, size_t n, const double* W, long count, const double* p, size_t np_,
                      const double* q, size_t nq, const double* F_S, size_t nf, const double* q_ps, const double* X,
                      const double* pi, const double* g, const double* bias, double tol,
                      double* out);

}  // namespace rss

namespace rss {

// Pinocchio's body regressor (pin.bodyRegressor) of n samples of body twist v and acceleration a
// (n x 6 each, gravity folded into a) into Y (n x 6 x 10): the wrench of a body is Y pi
void regressor_batch(const double* v, const double* a, size_t n, double* Y);

}  // namespace rss
