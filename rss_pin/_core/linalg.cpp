#include "linalg.hpp"

#include <algorithm>

namespace rss {

void sym_lstsq(const double* A, const double* y, int n, double rcond, double* x) {
    // cyclic Jacobi: V^T A V -> diag(lam), to machine precision in a handful of sweeps
    double S[64], V[64];
    for (int i = 0; i < n * n; ++i) {
        S[i] = A[i];
        V[i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
    }
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off = 0.0, diag = 0.0;
        for (int p = 0; p < n; ++p) {
            diag += S[n * p + p] * S[n * p + p];
            for (int q = p + 1; q < n; ++q) off += S[n * p + q] * S[n * p + q];
        }
        if (off <= 1e-36 * diag || off == 0.0) break;
        for (int p = 0; p < n; ++p)
            for (int q = p + 1; q < n; ++q) {
                double apq = S[n * p + q];
                if (apq == 0.0) continue;
                double theta = (S[n * q + q] - S[n * p + p]) / (2.0 * apq);
                double t = std::copysign(1.0, theta) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
                double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < n; ++k) {  // columns p, q
                    double skp = S[n * k + p], skq = S[n * k + q];
                    S[n * k + p] = c * skp - s * skq;
                    S[n * k + q] = s * skp + c * skq;
                }
                for (int k = 0; k < n; ++k) {  // rows p, q
                    double spk = S[n * p + k], sqk = S[n * q + k];
                    S[n * p + k] = c * spk - s * sqk;
                    S[n * q + k] = s * spk + c * sqk;
                }
                for (int k = 0; k < n; ++k) {
                    double vkp = V[n * k + p], vkq = V[n * k + q];
                    V[n * k + p] = c * vkp - s * vkq;
                    V[n * k + q] = s * vkp + c * vkq;
                }
            }
    }
    double top = 0.0;
    for (int k = 0; k < n; ++k) top = std::max(top, std::fabs(S[n * k + k]));
    for (int i = 0; i < n; ++i) x[i] = 0.0;
    for (int k = 0; k < n; ++k) {
        double lam = S[n * k + k];
        if (std::fabs(lam) > rcond * top && lam != 0.0) {
            double c = 0.0;
            for (int i = 0; i < n; ++i) c += V[n * i + k] * y[i];
            c /= lam;
            for (int i = 0; i < n; ++i) x[i] += c * V[n * i + k];
        }
    }
}

}  // namespace rss
