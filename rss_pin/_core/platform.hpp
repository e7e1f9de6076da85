// One platform's closed chain: inverse and forward kinematics, the inverse Jacobian, and the exact
// intervals of the workspace along the aux axis' direction (a slide) or about its axis (a turntable).
// Status codes: 0 ok, 1 pose infeasible, 2 singular, 3 not converged.
#pragma once

#include "layout.hpp"
#include "linalg.hpp"

namespace rss {

// views into a platform's packed geometry (rss_pin._kernels.pack_geometry)
struct Geo {
    const double* g;
    explicit Geo(const double* geo) : g(geo) {}
    const double* axis_local() const { return g + G::AXIS_LOCAL; }
    const double* axis() const { return g + G::AXIS; }
    const double* Mrot() const { return g + G::MROT; }
    const double* Mtrans() const { return g + G::MTRANS; }
    const double* base() const { return g + G::BASE; }
    const double* top() const { return g + G::TOP; }
    const double* nu() const { return g + G::NU; }
    const double* ns() const { return g + G::NS; }
    const double* lmin() const { return g + G::LMIN; }
    const double* lmax() const { return g + G::LMAX; }
    const double* neutral_p() const { return g + G::NEUTRAL_P; }
    const double* neutral_R() const { return g + G::NEUTRAL_R; }
    const double* vleg() const { return g + G::VLEG; }
    double sc(int k) const { return g[G::SC + k]; }
    bool revolute() const { return sc(G::REVOLUTE) > 0.5; }
};

struct Violation {
    double excess;
    int kind;  // 0 min length, 1 max, 2/3 the universal/spherical cone, 4 the plate's yaw
    int leg;   // -1 for the yaw
    double value;
};

struct Interval {
    double lo;
    int klo;
    double hi;
    int khi;
    int status;
};

void leg_vectors(const double* p, const double* R, const double* base, const double* top, double* d);
void lengths(const double* p, const double* R, const double* base, const double* top, double* out);
double plate_yaw(const double* R, const double* neutral_R);
Violation worst_violation(const double* p, const double* R, const double* base, const double* top, const double* nu,
                          const double* ns, const double* lmin, const double* lmax, double cone_u, double cone_s,
                          double yaw_limit, const double* neutral_R);
void inverse_jacobian(const double* p, const double* R, const double* base, const double* top, double* J, double* L);
// Newton on l(p, R) = target from (p, R), into (p_out, R_out); returns the status
int fk_newton(const double* target, const double* p, const double* R, const double* base, const double* top,
              double tol, int max_iter, double* p_out, double* R_out, int* iterations, double* residual);
Interval x_interval(const double* p, const double* R, const double* base, const double* top, const double* e,
                    const double* nu, const double* ns, const double* lmin, const double* lmax, double cu, double cs);
Interval yaw_interval(const double* p, const double* R, const double* base, const double* top, const double* e,
                      const double* nu, const double* ns, const double* lmin, const double* lmax, double cu,
                      double cs, double yaw_limit, const double* neutral_R);
int quartic_real_roots(double c4, double c3, double c2, double c1, double c0, double* roots);
// the pose (o, Rc) of {C} in {0} at the aux position aux
void carriage(double aux, bool revolute, const double* axis_local, const double* Mrot, const double* Mtrans,
              double* o, double* Rc);
// forward kinematics of q = [aux, l1..l6] from the guess (p, R) of {P} in {C}, and the plate's pose
// in {0}; returns the status
int plate_from_joints(const double* q, const double* p, const double* R, const double* geo, double tol, double* p1,
                      double* R1, double* pw, double* Rw);

}  // namespace rss

namespace rss {

// ForwardKinematics.solve's checks and solve in one call: the lengths finite and within their
// strokes (to tol), Newton from (p, R), then (check) every cone and the yaw to tol
struct FkResult {
    int code;  // 0 solved; 1 an input not finite or of the wrong size; 2 a length outside its stroke
               // (leg); 3 Newton failed (status, iterations, residual); 4 a limit passed (kind, leg, value)
    int status, iterations, kind, leg;
    double residual, value;
};
FkResult fk_solve(const double* target, size_t n_target, const double* p, const double* R, const double* geo,
                  double tol, int max_iter, bool check, double* p_out, double* R_out);

}  // namespace rss

namespace rss {

// the six leg lengths of n poses (positions n x 3, rotations n x 3 x 3) into out (n x 6)
void lengths_batch(const double* positions, const double* rotations, size_t n, const double* base, const double* top,
                   double* out);

}  // namespace rss
