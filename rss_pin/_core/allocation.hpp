// The controller's tick: the state's context (inverse Jacobian, lengths, the aux share, the QP's
// bounds, the exact interval), the exact check of a step, and the allocation QP's fill, closed form
// and feasibility.
#pragma once

#include "platform.hpp"

namespace rss {

constexpr double BAND_TOL = 1e-10;  // m: a leg this far past its margin band is in it (the QP's tolerance times dt)
constexpr double MET_TOL = 1e-12;   // m/s, rad/s: how far the closed form's rounding may pass a bound

struct TickState {
    double J[36], L[6], share[6], lb[7], ub[7];
    double lo, hi, h, ws_plat, ws_aux;
    double Rc[9], g[3], yaw_row[4];
    int status;
};

struct Step {  // a state after a step
    double aux, pw[3], Rw[9], p[3], R[9], L[6];
};

void tick_state(double aux, const double* pw, const double* p, const double* R, const double* geo, TickState& s);
bool advance(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
             const double* L_prev, const double* geo, Step& out);
bool command_share(const double* J, const double* Rc, const double* t, const double* w, const double* lb,
                   const double* ub, const double* g, double* u, double* kappa, double* yaw_s);
void accel_bounds(const double* lb, const double* ub, const double* rates, const double* a, const double* pos,
                  const double* lo, const double* hi, double dt, const double* b, double* lb2, double* ub2);
bool band_excess(const double* L1, const double* L0, const double* z_legs, double dt, const double* lmin,
                 const double* lmax, double margin, double* delta);
int check_step(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
               const double* L_prev, const double* z_legs, bool use_z, const double* geo, double* delta, Step& out);
void qp_rows(double* A, double* lb_qp, double* ub_qp, double* C, double* c_lo, double* c_hi, const double* w,
             const double* share, double kappa, const double* lb, const double* ub, double yaw_a, double yaw_s,
             double yaw_lo, double yaw_hi, bool hard);
void track_rates(double aux1, double aux0, const double* L1, const double* L0, double dt, const double* linear,
                 double* rates, double* lin_err, double* err_last, bool valid);
double backtrack(double aux, const double* pw, const double* Rw, const double* t, double s, double a_rate,
                 const double* L_prev, const double* geo, Step& out);
void store_state(double* X, double aux, const TickState& s);
int tick_state_into(double aux, const double* pw, const double* p, const double* R, const double* geo, double* X);
bool prepare_qp(double* X, const double* t, bool valid, const double* acc, bool use_acc, double dt, double* A,
                double* lb_qp, double* ub_qp, double* C, double* c_lo, double* c_hi, bool hard);
struct Accept {
    bool ok;
    double s, a_rate;
    int code;
};
Accept accept_into(const double* t, const double* z, const double* geo, double dt, bool valid, double* X,
                   double* delta_out);
void store_pose(double* X, const double* pw, const double* Rw, const double* p, const double* R);
bool qp_feasible(const double* A, const double* lb, const double* ub, const double* C, double yl, double yu, bool hard,
                 double tol);
bool qp_met(const double* H, const double* g, const double* A, const double* lb, const double* ub, const double* C,
            double yl, double yu, bool hard, double* x, double* y, double* z);

}  // namespace rss
