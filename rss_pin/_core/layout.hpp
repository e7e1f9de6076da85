// The flat state arrays' layouts, named once: the compiled core reads them from here and the
// Python side from the module's constants (bindings.cpp exports each name).
#pragma once

namespace rss {

// pack_geometry's array of one platform (rss_pin/_kernels.py builds it in this order)
namespace G {
constexpr int AXIS_LOCAL = 0, AXIS = 3, MROT = 6, MTRANS = 15, BASE = 18, TOP = 36, NU = 54, NS = 72,
              LMIN = 90, LMAX = 96, NEUTRAL_P = 102, NEUTRAL_R = 105, VLEG = 114, SC = 120, SIZE = 132;
// the scalars at SC: revolute, cos of the cones, the cones, aux lower and upper, margin, speed margin,
// aux velocity, dt, yaw limit
constexpr int REVOLUTE = 0, COS_U = 1, COS_S = 2, CONE_U = 3, CONE_S = 4, AUX_LO = 5, AUX_HI = 6, MARGIN = 7,
              SPEED_MARGIN = 8, VAUX = 9, DT = 10, YAW_LIMIT = 11;
}  // namespace G

// the controller's tick context (allocation.cpp)
constexpr int X_Q = 0, X_L = 1, X_J = 7, X_SH = 43, X_LB = 49, X_UB = 56;
constexpr int X_LO = 63, X_HI = 64, X_H = 65, X_WSP = 66, X_WSA = 67, X_RC = 68, X_G = 77, X_YAW = 80, X_ST = 84;
constexpr int X_RT = 85, X_LE = 92, X_EL = 98;
constexpr int X_LBQ = 104, X_UBQ = 111, X_U = 118, X_KAPPA = 124, X_YAWS = 125;
constexpr int X_PW = 126, X_RW = 129, X_P = 138, X_R = 141;
constexpr int X_SIZE = 150;

// the emulated lab's state of one platform
constexpr int U_P = 0, U_R = 3, U_T = 12, U_PW = 13, U_RW = 16, U_V = 25, U_A = 31, U_RL = 37, U_PL = 46,
              U_F = 49, U_H = 55;
constexpr int U_SIZE = 56;
// ... and its constants
constexpr int C_RL0 = 0, C_PL0 = 9, C_RPS = 12, C_XSP = 21, C_PI = 57, C_G = 67, C_ZERO = 70, C_CPU = 77,
              C_PLATE = 84;
constexpr int C_SIZE = 94;

// the loop's history of commanded plate poses and joints: the last pose and joints, each axis' servo
// (SERVO_AXES values) and its cache of step matrices; a row a command: the plate's body twist over the
// step, each joint's rate, each joint's servo state (3 a joint)
constexpr int M_N = 0, M_R = 1, M_P = 10, M_Q = 13, M_SV = 20, M_SC = 41, M_T = 286;
constexpr int M_W = 34, M_WQ = 6, M_WS = 13;
// cmd_motion's result: the commanded body twist and acceleration, each joint's servo deviation's rate
// and acceleration
constexpr int MOTION_SIZE = 26;

// one platform's axes in the emulated lab (A_MC: each axis' cache of its servo's step matrices)
constexpr int A_N = 0, A_YV = 1, A_TY = 2, A_Y = 3, A_LV = 10, A_TL = 11, A_QL = 12, A_VL = 19, A_S = 26,
              A_MC = 47, A_T = 292;

// the emulated lab's noise of one sample
constexpr int NOISE_WRENCH = 0, NOISE_ENCODER = 6, NOISE_SIDE = 13;
constexpr int NOISE_SIZE = 2 * NOISE_SIDE;

// the emulated contact's constants: the geometry, then its law (LAW_SIZE values from K_LAW), friction
constexpr int K_RC = 0, K_PC = 9, K_RT = 12, K_PT = 21, K_TIP = 24, K_FACE = 27, K_N = 30, K_HALF = 33,
              K_LAW = 34, K_MU = 40, K_SLIP = 41;
constexpr int K_SIZE = 42;
// a contact law: [kind, stiffness, damping, exponent, depth, restitution]
constexpr int LAW_KIND = 0, LAW_K = 1, LAW_C = 2, LAW_EXPONENT = 3, LAW_DEPTH = 4, LAW_RESTITUTION = 5;
constexpr int LAW_SIZE = 6;
// the laws' kinds: k d + c d'; d^n (k + c d'); k d (1 + (d / depth)^2) + c d'; Hunt-Crossley with
// Flores's damping, k d^n (1 + 8 (1 - e) / (5 e) d' / v0)
constexpr int LAW_LINEAR = 0, LAW_POWER = 1, LAW_STIFFENING = 2, LAW_FLORES = 3;
// the emulated contact's state between samples: [in it, t, d, the tip in the face's axes (3), onset speed]
constexpr int CONTACT_STATE = 7;

// the loop's contact model: f = max(0, a1 s + an s^n + a3 s^3 + s' (c0 + cn s^n)), s = d - d0 > 0, and
// Coulomb's friction mu, regularised below slip [m/s]
constexpr int MODEL_A1 = 0, MODEL_AN = 1, MODEL_A3 = 2, MODEL_C0 = 3, MODEL_CN = 4, MODEL_N = 5, MODEL_D0 = 6,
              MODEL_MU = 7, MODEL_SLIP = 8;
constexpr int MODEL_SIZE = 9;

// a servo model [lag, omega, zeta]; the axes' servo is one a row for the aux and the six legs
constexpr int SERVO_LAG = 0, SERVO_OMEGA = 1, SERVO_ZETA = 2, SERVO_AXES = 21;

}  // namespace rss
