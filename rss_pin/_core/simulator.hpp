// The simulator loop's compiled parts: the bodies' steps, the contact between them, the commanded
// history and its servo model, the emulated lab (axes, platforms, sensors, contact) and the loop's
// reading of the lab's samples.
#pragma once

#include <cstddef>
#include <cstdint>

#include "layout.hpp"
#include "linalg.hpp"
#include "platform.hpp"

namespace rss {

// a body in {L}: centre of mass, velocity, orientation, angular momentum, inverse body inertia, mass
struct Body {
    double* c;
    double* v;
    double* R;
    double* L;
    const double* Iinv;
    double mass;
};

struct PairState {
    double d, dd, x[3], n[3], slip[3];
    bool inside;
    double Ua[6], Ub[6];
};

// the contact's fixed geometry: the tip in the first body, the face's point and normal in the second
struct Face {
    const double* tip;
    const double* face;
    const double* normal;
    double half;
};

void body_wrench(const double* pi, const double* R_0S, const double* v, const double* a, const double* g,
                 double* out);
void body_step(const double* c, const double* v, const double* R, const double* L, const double* Iinv, double mass,
               const double* W, const double* Phi, const double* Gam, const double* origin, double h, double* c1,
               double* v1, double* R1, double* L1);
void pair_kinematics(const Face& f, const double* ca, const double* Ra, const double* va, const double* wa,
                     const double* cb, const double* Rb, const double* vb, const double* wb, PairState& s);
void pair_state(const Face& f, const double* ca, const double* Ra, const double* va, const double* La,
                const double* Iia, const double* cb, const double* Rb, const double* vb, const double* Lb,
                const double* Iib, PairState& s);
void pair_step_held(Body& a, Body& b, const double* Wa, const double* Wb, double f, const double* Ua,
                    const double* Ub, const double* Phi, const double* Gam, const double* origin, double h,
                    double* fa, double* fb);
bool pair_advance_held(const Face& f, Body& a, Body& b, const double* Wa, const double* Wb, double force, bool ready,
                       double meeting, double margin, const double* Phi, const double* Gam, const double* origin,
                       double h, double* U, double* fa, double* fb);
// the contact model's normal force (theta: MODEL_SIZE values, layout.hpp) at s = d - d0 and its rate
double model_force(const double* theta, double s, double ds);
void model_contact(const double* ca, const double* va, const double* Ra, const double* La, const double* Iia,
                   const double* cb, const double* vb, const double* Rb, const double* Lb, const double* Iib,
                   const Face& f, const double* theta, double* Wa, double* Wb);
void substep_pair(Body& a, Body& b, const double* held_a, const double* held_b, const Face& f, const double* theta,
                  const double* Phi_h, const double* Gam_h, const double* Phi_2, const double* Gam_2,
                  const double* origin, double h, int n, double* mean_wrench);
double body_energy(double mass, const double* v, const double* R, const double* Iinv, const double* L);
void plate_twist(const double* R_B, const double* c_B, const double* R_0L, const double* p_0L, const double* R_BP,
                 const double* p_BP, const double* pw, const double* Rw, double dt, double* out);

// the servo of an axis: a first-order lag in series with a second-order response; its states as
// deviations from the input u, whose slope r is held over a step: z = [y1 - u, x - u, x', r]
void servo_step_matrix(double lag, double omega, double zeta, double h, double* M);
void servo_steady(double lag, double omega, double zeta, double r, double* z);
inline double servo_output(double omega, const double* z) { return omega > 0.0 ? z[1] : z[0]; }

// a history array [header (head), count at 0, times (cap), rows (cap x width)] of size n
int64_t dropped(double* B, size_t size, int head, int width, int64_t k);
// a commanded pose T_0P = (R, p) and its joints q [aux, l1..l6] for time t; the commanded motion at t
// (MOTION_SIZE values: the plate's body twist and acceleration, each joint's servo deviation's rate and
// acceleration); whether the history has any servo
bool cmd_push(double* B, size_t size, double t, const double* R, const double* p, const double* q);
void cmd_motion(double* B, size_t size, double t, double dt, double* out);
bool any_servo_of(const double* B);

int emulate_unit(const double* q, double t, double* st, const double* geo, const double* cst);
bool axes_push(double* B, size_t size, double t, const double* q);
void axes_stream(double* B, size_t size, double t, double extrapolate, double* u, double* r);
void axes_reached(double* B, size_t size, double t, const double* servo, double extrapolate, const double* acc,
                  bool use_acc, double* out);
void axes_replay(double* B, size_t size, const double* times, size_t n, const double* servo, double* out);
// one axis' joint at the sample times S (m, increasing) under the targets U for the times T (n,
// increasing; linear between them, held outside), after a delay and through the servo [lag, omega,
// zeta], at rest in its steady state at the first sample -- as axes_reached replays them
void servo_replay(const double* T, const double* U, size_t n, const double* S, size_t m, double delay,
                  const double* servo, double* out);
// the emulated contact's normal force: a law of LAW_SIZE values (layout.hpp) at the penetration d and
// its rate, v0 the contact's onset speed (Flores's law; no less than FLORES_ONSET)
constexpr double FLORES_ONSET = 0.01;
double law_force(const double* law, double d, double dd, double v0);
void emulate_contact(double t, const double* stc, const double* stt, const double* k, double* prev, double* out);

// one side of the emulated lab (emulate_pair's arguments for it)
struct LabSide {
    double* B;
    size_t size;
    const double* servo;
    double extrapolate;
    const double* acc;
    bool use_acc;
    double* st;
    const double* geo;
    const double* cst;
};
int emulate_pair(double t, const LabSide& c, const LabSide& tg, const double* k, double* prev, bool contact,
                 double* out, const double* noise, bool noisy, const double* sd, const double* resolution,
                 const double* bias_c, const double* bias_t, int64_t* counts_c, int64_t* counts_t, double* wrench_c,
                 double* wrench_t);

// joint rates dq (7) as the plate's body twist at the state's pose (its Jacobians)
void joints_to_body(const double* st, const double* geo, const double* dq, double* out);
// the compensated reading at the joints q: the commanded body motion (v, a) plus, unless null, each
// joint's servo deviation (its rates, then accelerations: 14) mapped onto the plate
int sense_unit(const double* q, double* st, const double* geo, const double* cst, const double* F_S, const double* v,
               const double* a, const double* bias, const double* com_S, const double* R_B, double* out, size_t n_out,
               const double* joint_motion = nullptr);
void leg_forces_unit(const double* st, const double* geo, const double* cst, const double* Rw, const double* v,
                     const double* a, const double* F_S, double* out);
void measure_pair(const double* stc, const double* stt, const double* Fc, const double* Ft, const double* k,
                  double* out);

// one side of the loop's reading (sense_pair's arguments for it)
struct SenseSide {
    const double* counts;  // the encoder counts, as numbers
    const double* F_S;
    double* st;
    const double* geo;
    const double* cst;
    double* B;
    size_t size;
    const double* bias;
    const double* com;
    const double* R_B;
    double* out;
    size_t n_out;
};
int sense_side(const SenseSide& s, double t, double dt);
int sense_pair(const SenseSide& c, const SenseSide& tg, double t, double dt, const double* k, double* m);
bool sample_ok(const double* w, size_t nw, const double* fb, const double* lo, const double* hi, size_t nfb);
void log_pair(double* row, const Body& a, const Body& b, int64_t at_energy);
void log_attitudes(double* row, int64_t at, const double* Ra, const double* La, const double* Iia, const double* Rb,
                   const double* Lb, const double* Iib);

// the contact estimator's least squares
void ls_accumulate(double* A, double* y, double d, double dd, double f);

}  // namespace rss
