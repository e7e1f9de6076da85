// The Python bindings of the compiled core (rss_pin._native), one function a kernel of
// rss_pin/_kernels.py, with the same arguments and results. Arrays are float64 and C-contiguous: an
// input of another dtype or layout is converted, an output (written in place) must already be one,
// or the call raises TypeError -- a converted copy would silently drop the writes.
#include <nanobind/nanobind.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <tuple>

#include "allocation.hpp"
#include "arrays.hpp"
#include "hardware.hpp"
#include "layout.hpp"
#include "linalg.hpp"
#include "platform.hpp"
#include "simulator.hpp"
#include "zerog.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace rss;

namespace {

using rss::py::Any;
using rss::py::I64;
using rss::py::In;
using rss::py::Out;

// the length of a one-dimensional array, 0 for any other (a kernel then refuses it)
template <typename A>
size_t vector_size(const A& a) {
    return a.ndim() == 1 ? a.shape(0) : 0;
}
inline size_t vector_size(const Any& a) {
    return PyArray_NDIM(a.a) == 1 ? static_cast<size_t>(PyArray_DIM(a.a, 0)) : 0;
}

// the array's data once it holds at least n numbers (a kernel reads that many)
template <typename A>
auto at_least(const A& a, size_t n, const char* name) {
    if (a.size() < n)
        throw std::invalid_argument(std::string(name) + ": " + std::to_string(a.size()) + " values, needs " +
                                    std::to_string(n));
    return a.data();
}
#define P(a, n) at_least(a, n, #a)

// a Python truth value (bool, numpy.bool_, ...)
inline bool truth(nb::handle h) {
    int r = PyObject_IsTrue(h.ptr());
    if (r < 0) throw nb::python_error();
    return r == 1;
}

// a new, uninitialised numpy array of the given shape, and its data
template <typename T, int TYPE>
nb::object empty_array(std::initializer_list<size_t> shape, T** data) {
    npy_intp dims[4];
    int nd = 0;
    for (size_t s : shape) dims[nd++] = static_cast<npy_intp>(s);
    PyObject* o = PyArray_SimpleNew(nd, dims, TYPE);
    if (!o) throw nb::python_error();
    *data = static_cast<T*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o)));
    return nb::steal(o);
}

// a new numpy array of the given shape holding prod(shape) values from src
template <typename T, int TYPE>
nb::object new_array(const T* src, std::initializer_list<size_t> shape) {
    size_t n = 1;
    for (size_t s : shape) n *= s;
    T* data;
    nb::object o = empty_array<T, TYPE>(shape, &data);
    std::memcpy(data, src, n * sizeof(T));
    return o;
}

nb::object array(const double* src, std::initializer_list<size_t> shape) {
    return new_array<double, NPY_DOUBLE>(src, shape);
}

nb::object array_i64(const int64_t* src, size_t n) { return new_array<int64_t, NPY_INT64>(src, {n}); }

// a vector of numbers (any integer or float dtype, any strides) as doubles
void read_numbers(const Any& any, double* out, size_t n, const char* name) {
    PyArrayObject* a = any.a;
    if (PyArray_NDIM(a) != 1 || static_cast<size_t>(PyArray_DIM(a, 0)) < n)
        throw std::invalid_argument(std::string(name) + ": needs a vector of " + std::to_string(n) + " values");
    const char* base = static_cast<const char*>(PyArray_DATA(a));
    npy_intp s = PyArray_STRIDE(a, 0);
    int t = PyArray_TYPE(a);
    if (!PyArray_ISNOTSWAPPED(a)) throw std::invalid_argument(std::string(name) + ": needs native byte order");
    for (size_t i = 0; i < n; ++i) {
        const char* p = base + static_cast<npy_intp>(i) * s;
        switch (t) {
            case NPY_DOUBLE: out[i] = *reinterpret_cast<const double*>(p); break;
            case NPY_FLOAT: out[i] = *reinterpret_cast<const float*>(p); break;
            case NPY_INT64: out[i] = static_cast<double>(*reinterpret_cast<const int64_t*>(p)); break;
            case NPY_UINT64: out[i] = static_cast<double>(*reinterpret_cast<const uint64_t*>(p)); break;
            case NPY_INT32: out[i] = *reinterpret_cast<const int32_t*>(p); break;
            case NPY_UINT32: out[i] = *reinterpret_cast<const uint32_t*>(p); break;
            case NPY_INT16: out[i] = *reinterpret_cast<const int16_t*>(p); break;
            case NPY_UINT16: out[i] = *reinterpret_cast<const uint16_t*>(p); break;
            case NPY_INT8: out[i] = *reinterpret_cast<const int8_t*>(p); break;
            case NPY_UINT8: out[i] = *reinterpret_cast<const uint8_t*>(p); break;
            default: throw std::invalid_argument(std::string(name) + ": needs integer or float values");
        }
    }
}

Body body(Out& c, Out& v, Out& R, Out& L, const In& Iinv, double mass) {
    return Body{at_least(c, 3, "c"), at_least(v, 3, "v"), at_least(R, 9, "R"), at_least(L, 3, "L"),
                at_least(Iinv, 9, "Iinv"), mass};
}

Face face_of(const In& tip, const In& face, const In& normal, double half) {
    return Face{at_least(tip, 3, "tip"), at_least(face, 3, "face"), at_least(normal, 3, "normal"), half};
}

nb::tuple pair_tuple(const PairState& s) {
    return nb::make_tuple(s.d, s.dd, array(s.x, {3}), array(s.n, {3}), array(s.slip, {3}), s.inside,
                          array(s.Ua, {6}), array(s.Ub, {6}));
}

nb::tuple step_tuple(const Step& s) {
    return nb::make_tuple(s.aux, array(s.pw, {3}), array(s.Rw, {3, 3}), array(s.p, {3}), array(s.R, {3, 3}),
                          array(s.L, {6}));
}

// log_pair of two bodies given by their arrays (only read)
void log_bodies(Out& row, const In& ca, const In& va, const In& Ra, const In& La, const In& Iia, double ma,
                const In& cb, const In& vb, const In& Rb, const In& Lb, const In& Iib, double mb, int64_t at_energy) {
    if (at_energy < 13 || static_cast<size_t>(at_energy) >= row.size())
        throw std::invalid_argument("at_energy: outside the row");
    Body a{const_cast<double*>(P(ca, 3)), const_cast<double*>(P(va, 3)), const_cast<double*>(P(Ra, 9)),
           const_cast<double*>(P(La, 3)), P(Iia, 9), ma};
    Body b{const_cast<double*>(P(cb, 3)), const_cast<double*>(P(vb, 3)), const_cast<double*>(P(Rb, 9)),
           const_cast<double*>(P(Lb, 3)), P(Iib, 9), mb};
    log_pair(row.data(), a, b, at_energy);
}

SenseSide sense_args(const double* counts, const In& F, Out& st, const In& geo, const In& cst, Out& B, const In& bias,
                     const In& com, const In& RB, Out& out) {
    return SenseSide{counts, at_least(F, 6, "F_S"), at_least(st, U_SIZE, "st"), at_least(geo, G::SIZE, "geo"),
                     at_least(cst, C_SIZE, "cst"), at_least(B, M_T + 1, "B"), B.size(), at_least(bias, 6, "bias"),
                     at_least(com, 3, "com_S"), at_least(RB, 9, "R_B"), at_least(out, 12, "out"), out.size()};
}

}  // namespace

NB_MODULE(_native, m) {
    if (_import_array() < 0) throw nb::python_error();
    m.doc() = "The compiled core of rss_pin: the per-tick kernels (rss_pin._kernels documents each).";

    // --- the layouts ---------------------------------------------------------------------------------
#define EXPORT(name) m.attr(#name) = name
    EXPORT(X_Q); EXPORT(X_L); EXPORT(X_J); EXPORT(X_SH); EXPORT(X_LB); EXPORT(X_UB); EXPORT(X_LO); EXPORT(X_HI);
    EXPORT(X_H); EXPORT(X_WSP); EXPORT(X_WSA); EXPORT(X_RC); EXPORT(X_G); EXPORT(X_YAW); EXPORT(X_ST);
    EXPORT(X_RT); EXPORT(X_LE); EXPORT(X_EL); EXPORT(X_LBQ); EXPORT(X_UBQ); EXPORT(X_U); EXPORT(X_KAPPA);
    EXPORT(X_YAWS); EXPORT(X_PW); EXPORT(X_RW); EXPORT(X_P); EXPORT(X_R); EXPORT(X_SIZE);
    EXPORT(U_P); EXPORT(U_R); EXPORT(U_T); EXPORT(U_PW); EXPORT(U_RW); EXPORT(U_V); EXPORT(U_A); EXPORT(U_RL);
    EXPORT(U_PL); EXPORT(U_F); EXPORT(U_H); EXPORT(U_SIZE);
    EXPORT(C_RL0); EXPORT(C_PL0); EXPORT(C_RPS); EXPORT(C_XSP); EXPORT(C_PI); EXPORT(C_G); EXPORT(C_ZERO);
    EXPORT(C_CPU); EXPORT(C_PLATE); EXPORT(C_SIZE);
    EXPORT(M_N); EXPORT(M_R); EXPORT(M_P); EXPORT(M_Q); EXPORT(M_SV); EXPORT(M_SC); EXPORT(M_T); EXPORT(M_W);
    EXPORT(M_WQ); EXPORT(M_WS); EXPORT(MOTION_SIZE);
    EXPORT(A_N); EXPORT(A_YV); EXPORT(A_TY); EXPORT(A_Y); EXPORT(A_LV); EXPORT(A_TL); EXPORT(A_QL); EXPORT(A_VL);
    EXPORT(A_S); EXPORT(A_MC); EXPORT(A_T);
    EXPORT(NOISE_WRENCH); EXPORT(NOISE_ENCODER); EXPORT(NOISE_SIDE); EXPORT(NOISE_SIZE);
    EXPORT(K_RC); EXPORT(K_PC); EXPORT(K_RT); EXPORT(K_PT); EXPORT(K_TIP); EXPORT(K_FACE); EXPORT(K_N);
    EXPORT(K_HALF); EXPORT(K_LAW); EXPORT(K_MU); EXPORT(K_SLIP); EXPORT(K_SIZE);
    EXPORT(LAW_KIND); EXPORT(LAW_K); EXPORT(LAW_C); EXPORT(LAW_EXPONENT); EXPORT(LAW_DEPTH); EXPORT(LAW_RESTITUTION);
    EXPORT(LAW_SIZE); EXPORT(LAW_LINEAR); EXPORT(LAW_POWER); EXPORT(LAW_STIFFENING); EXPORT(LAW_FLORES);
    EXPORT(CONTACT_STATE); m.attr("FLORES_ONSET") = FLORES_ONSET;
    EXPORT(SERVO_LAG); EXPORT(SERVO_OMEGA); EXPORT(SERVO_ZETA); EXPORT(SERVO_AXES);
    EXPORT(MODEL_A1); EXPORT(MODEL_AN); EXPORT(MODEL_A3); EXPORT(MODEL_C0); EXPORT(MODEL_CN); EXPORT(MODEL_N);
    EXPORT(MODEL_D0); EXPORT(MODEL_MU); EXPORT(MODEL_SLIP); EXPORT(MODEL_SIZE);
    EXPORT(BAND_TOL); EXPORT(MET_TOL);
    // pack_geometry's array: each part's offset, and the scalars' places from GEO_SC
    m.attr("GEO_AXIS_LOCAL") = G::AXIS_LOCAL; m.attr("GEO_AXIS") = G::AXIS; m.attr("GEO_MROT") = G::MROT;
    m.attr("GEO_MTRANS") = G::MTRANS; m.attr("GEO_BASE") = G::BASE; m.attr("GEO_TOP") = G::TOP;
    m.attr("GEO_NU") = G::NU; m.attr("GEO_NS") = G::NS; m.attr("GEO_LMIN") = G::LMIN; m.attr("GEO_LMAX") = G::LMAX;
    m.attr("GEO_NEUTRAL_P") = G::NEUTRAL_P; m.attr("GEO_NEUTRAL_R") = G::NEUTRAL_R; m.attr("GEO_VLEG") = G::VLEG;
    m.attr("GEO_SC") = G::SC; m.attr("GEO_SIZE") = G::SIZE;
    m.attr("GEO_REVOLUTE") = G::REVOLUTE; m.attr("GEO_COS_U") = G::COS_U; m.attr("GEO_COS_S") = G::COS_S;
    m.attr("GEO_CONE_U") = G::CONE_U; m.attr("GEO_CONE_S") = G::CONE_S; m.attr("GEO_AUX_LO") = G::AUX_LO;
    m.attr("GEO_AUX_HI") = G::AUX_HI; m.attr("GEO_MARGIN") = G::MARGIN; m.attr("GEO_SPEED_MARGIN") = G::SPEED_MARGIN;
    m.attr("GEO_VAUX") = G::VAUX; m.attr("GEO_DT") = G::DT; m.attr("GEO_YAW_LIMIT") = G::YAW_LIMIT;
#undef EXPORT

    // --- linear algebra and rotations ----------------------------------------------------------------
    m.def("solve6", [](const In& J, const In& r) {
        double x[6];
        double det = solve6(P(J, 36), P(r, 6), x);
        return nb::make_tuple(array(x, {6}), det);
    });
    m.def("exp_so3_left", [](const In& w, const In& R) {
        double out[9];
        const double* wp = P(w, 3);
        exp_so3_left(wp[0], wp[1], wp[2], P(R, 9), out);
        return array(out, {3, 3});
    });
    m.def("log3", [](const In& R) {
        double w[3];
        log3(P(R, 9), w);
        return array(w, {3});
    });
    m.def("log6", [](const In& R, const In& p) {
        double out[6];
        log6(P(R, 9), P(p, 3), out);
        return array(out, {6});
    });
    m.def("body_twist", [](const In& R0, const In& p0, const In& R1, const In& p1, double h) {
        double out[6];
        body_twist(P(R0, 9), P(p0, 3), P(R1, 9), P(p1, 3), h, out);
        return array(out, {6});
    });
    m.def("expm_small", [](const In& A) {
        if (A.ndim() != 2 || A.shape(0) != A.shape(1) || A.shape(0) > 4)
            throw std::invalid_argument("A: needs a square matrix of at most 4 x 4");
        int n = static_cast<int>(A.shape(0));
        double E[16];
        expm_small(A.data(), n, E);
        return array(E, {size_t(n), size_t(n)});
    });
    m.def(
        "quaternion_wxyz", [](const In& R, Out& out) { quaternion_wxyz(P(R, 9), P(out, 4)); }, "R"_a,
        "out"_a.noconvert());
    m.def("sym_lstsq", [](const In& A, const In& y, double rcond) {
        size_t n = y.size();
        if (n > 8 || A.size() != n * n) throw std::invalid_argument("A, y: needs A n x n and y of n <= 8 values");
        double x[8];
        sym_lstsq(A.data(), y.data(), static_cast<int>(n), rcond, x);
        return array(x, {n});
    });
    m.def(
        "ls_accumulate", [](Out& A, Out& y, double d, double dd, double f) { ls_accumulate(P(A, 9), P(y, 3), d, dd, f); },
        "A"_a.noconvert(), "y"_a.noconvert(), "d"_a, "dd"_a, "f"_a);

    // --- the platform ---------------------------------------------------------------------------------
    m.def("leg_vectors", [](const In& p, const In& R, const In& base, const In& top) {
        double d[18];
        leg_vectors(P(p, 3), P(R, 9), P(base, 18), P(top, 18), d);
        return array(d, {6, 3});
    });
    m.def("lengths", [](const In& p, const In& R, const In& base, const In& top) {
        double out[6];
        lengths(P(p, 3), P(R, 9), P(base, 18), P(top, 18), out);
        return array(out, {6});
    });
    m.def("lengths_batch", [](const In& positions, const In& rotations, const In& base, const In& top) {
        size_t n = positions.size() / 3;
        if (positions.size() != 3 * n || rotations.size() != 9 * n)
            throw std::invalid_argument("positions, rotations: need n x 3 and n x 3 x 3 values");
        const double *b = P(base, 18), *t = P(top, 18);
        double* out;
        nb::object o = empty_array<double, NPY_DOUBLE>({n, 6}, &out);
        {
            nb::gil_scoped_release unlocked;  // (a batch is long enough for another thread to use the time)
            lengths_batch(positions.data(), rotations.data(), n, b, t, out);
        }
        return o;
    });
    m.def("plate_yaw", [](const In& R, const In& neutral_R) { return plate_yaw(P(R, 9), P(neutral_R, 9)); });
    m.def("worst_violation", [](const In& p, const In& R, const In& base, const In& top, const In& nu, const In& ns,
                                const In& lmin, const In& lmax, double cone_u, double cone_s, double yaw_limit,
                                const In& neutral_R) {
        Violation v = worst_violation(P(p, 3), P(R, 9), P(base, 18), P(top, 18), P(nu, 18), P(ns, 18), P(lmin, 6),
                                      P(lmax, 6), cone_u, cone_s, yaw_limit, P(neutral_R, 9));
        return std::make_tuple(v.excess, v.kind, v.leg, v.value);
    });
    m.def("inverse_jacobian", [](const In& p, const In& R, const In& base, const In& top) {
        double J[36], L[6];
        inverse_jacobian(P(p, 3), P(R, 9), P(base, 18), P(top, 18), J, L);
        return nb::make_tuple(array(J, {6, 6}), array(L, {6}));
    });
    m.def("fk_newton", [](const In& target, const In& p, const In& R, const In& base, const In& top, double tol,
                          int max_iter) {
        double p1[3], R1[9], err;
        int it;
        int status = fk_newton(P(target, 6), P(p, 3), P(R, 9), P(base, 18), P(top, 18), tol, max_iter, p1, R1, &it,
                               &err);
        return nb::make_tuple(array(p1, {3}), array(R1, {3, 3}), it, err, status);
    });
    m.def("x_interval", [](const In& p, const In& R, const In& base, const In& top, const In& e, const In& nu,
                           const In& ns, const In& lmin, const In& lmax, double cu, double cs) {
        Interval b = x_interval(P(p, 3), P(R, 9), P(base, 18), P(top, 18), P(e, 3), P(nu, 18), P(ns, 18), P(lmin, 6),
                                P(lmax, 6), cu, cs);
        return std::make_tuple(b.lo, b.klo, b.hi, b.khi, b.status);
    });
    m.def("yaw_interval", [](const In& p, const In& R, const In& base, const In& top, const In& e, const In& nu,
                             const In& ns, const In& lmin, const In& lmax, double cu, double cs, double yaw_limit,
                             const In& neutral_R) {
        Interval b = yaw_interval(P(p, 3), P(R, 9), P(base, 18), P(top, 18), P(e, 3), P(nu, 18), P(ns, 18),
                                  P(lmin, 6), P(lmax, 6), cu, cs, yaw_limit, P(neutral_R, 9));
        return std::make_tuple(b.lo, b.klo, b.hi, b.khi, b.status);
    });
    m.def("quartic_real_roots", [](double c4, double c3, double c2, double c1, double c0) {
        double roots[4] = {0, 0, 0, 0};
        int n = quartic_real_roots(c4, c3, c2, c1, c0, roots);
        return nb::make_tuple(array(roots, {4}), n);
    });
    m.def("carriage", [](double aux, nb::handle revolute, const In& axis_local, const In& Mrot, const In& Mtrans) {
        double o[3], Rc[9];
        carriage(aux, truth(revolute), P(axis_local, 3), P(Mrot, 9), P(Mtrans, 3), o, Rc);
        return nb::make_tuple(array(o, {3}), array(Rc, {3, 3}));
    });
    m.def("fk_solve", [](const In& target, const In& p, const In& R, const In& geo, double tol, int max_iter,
                         nb::handle check) {
        double p1[3], R1[9];
        FkResult r = fk_solve(target.data(), vector_size(target), P(p, 3), P(R, 9), P(geo, G::SIZE), tol, max_iter, truth(check), p1, R1);
        if (r.code == 0 || r.code == 4)
            return nb::make_tuple(r.code, array(p1, {3}), array(R1, {3, 3}), r.iterations, r.residual, r.status,
                                  r.kind, r.leg, r.value);
        return nb::make_tuple(r.code, nb::none(), nb::none(), r.iterations, r.residual, r.status, r.kind, r.leg,
                              r.value);
    });
    m.def("plate_from_joints", [](const In& q, const In& p, const In& R, const In& geo, double tol) {
        double p1[3], R1[9], pw[3], Rw[9];
        int status = plate_from_joints(P(q, 7), P(p, 3), P(R, 9), P(geo, G::SIZE), tol, p1, R1, pw, Rw);
        return nb::make_tuple(status, array(p1, {3}), array(R1, {3, 3}), array(pw, {3}), array(Rw, {3, 3}));
    });

    // --- the controller's tick --------------------------------------------------------------------------
    m.def("tick_state", [](double aux, const In& pw, const In& p, const In& R, const In& geo) {
        TickState s;
        tick_state(aux, P(pw, 3), P(p, 3), P(R, 9), P(geo, G::SIZE), s);
        return nb::make_tuple(array(s.J, {6, 6}), array(s.L, {6}), array(s.share, {6}), array(s.lb, {7}),
                              array(s.ub, {7}), s.lo, s.hi, s.h, s.ws_plat, s.ws_aux, array(s.Rc, {3, 3}),
                              array(s.g, {3}), array(s.yaw_row, {4}), s.status);
    });
    m.def("advance", [](double aux, const In& pw, const In& Rw, const In& t, double s, double a_rate,
                        const In& L_prev, const In& geo) {
        Step st;
        bool ok = advance(aux, P(pw, 3), P(Rw, 9), P(t, 6), s, a_rate, P(L_prev, 6), P(geo, G::SIZE), st);
        return nb::make_tuple(ok, st.aux, array(st.pw, {3}), array(st.Rw, {3, 3}), array(st.p, {3}),
                              array(st.R, {3, 3}), array(st.L, {6}));
    });
    m.def("command_share", [](const In& J, const In& Rc, const In& t, const In& w, const In& lb, const In& ub,
                              const In& g) {
        double u[6], kappa, yaw_s;
        bool fin = command_share(P(J, 36), P(Rc, 9), P(t, 6), P(w, 6), P(lb, 7), P(ub, 7), P(g, 3), u, &kappa, &yaw_s);
        return nb::make_tuple(array(u, {6}), kappa, fin, yaw_s);
    });
    m.def("accel_bounds", [](const In& lb, const In& ub, const In& rates, const In& a, const In& pos, const In& lo,
                             const In& hi, double dt, const In& b) {
        double lb2[7], ub2[7];
        accel_bounds(P(lb, 7), P(ub, 7), P(rates, 7), P(a, 7), P(pos, 7), P(lo, 7), P(hi, 7), dt, P(b, 7), lb2, ub2);
        return nb::make_tuple(array(lb2, {7}), array(ub2, {7}));
    });
    m.def("band_excess", [](const In& L1, const In& L0, const In& z_legs, double dt, const In& lmin, const In& lmax,
                            double margin) {
        double delta[6];
        bool out = band_excess(P(L1, 6), P(L0, 6), P(z_legs, 6), dt, P(lmin, 6), P(lmax, 6), margin, delta);
        return nb::make_tuple(out, array(delta, {6}));
    });
    m.def("check_step", [](double aux, const In& pw, const In& Rw, const In& t, double s, double a_rate,
                           const In& L_prev, const In& z_legs, nb::handle use_z, const In& geo) {
        double delta[6];
        Step st;
        int code = check_step(aux, P(pw, 3), P(Rw, 9), P(t, 6), s, a_rate, P(L_prev, 6), P(z_legs, 6), truth(use_z),
                              P(geo, G::SIZE), delta, st);
        return nb::make_tuple(code, array(delta, {6}), step_tuple(st));
    });
    m.def(
        "qp_rows",
        [](Out& A, Out& lb_qp, Out& ub_qp, Out& C, Out& c_lo, Out& c_hi, const In& w, const In& share, double kappa,
           const In& lb, const In& ub, double yaw_a, double yaw_s, double yaw_lo, double yaw_hi, nb::handle hard) {
            bool h = truth(hard);
            qp_rows(P(A, h ? 56 : 48), P(lb_qp, 7), P(ub_qp, 7), P(C, 8), P(c_lo, 1), P(c_hi, 1), P(w, 6),
                    P(share, 6), kappa, P(lb, 7), P(ub, 7), yaw_a, yaw_s, yaw_lo, yaw_hi, h);
        },
        "A"_a.noconvert(), "lb_qp"_a.noconvert(), "ub_qp"_a.noconvert(), "C"_a.noconvert(), "c_lo"_a.noconvert(),
        "c_hi"_a.noconvert(), "w"_a, "share"_a, "kappa"_a, "lb"_a, "ub"_a, "yaw_a"_a, "yaw_s"_a, "yaw_lo"_a,
        "yaw_hi"_a, "hard"_a);
    m.def(
        "track_rates",
        [](double aux1, double aux0, const In& L1, const In& L0, double dt, const In& linear, Out& rates, Out& lin_err,
           Out& err_last, nb::handle valid) {
            track_rates(aux1, aux0, P(L1, 6), P(L0, 6), dt, P(linear, 6), P(rates, 7), P(lin_err, 6), P(err_last, 6),
                        truth(valid));
        },
        "aux1"_a, "aux0"_a, "L1"_a, "L0"_a, "dt"_a, "linear"_a, "rates"_a.noconvert(), "lin_err"_a.noconvert(),
        "err_last"_a.noconvert(), "valid"_a);
    m.def("backtrack", [](double aux, const In& pw, const In& Rw, const In& t, double s, double a_rate,
                          const In& L_prev, const In& geo) {
        Step st;
        double lam = backtrack(aux, P(pw, 3), P(Rw, 9), P(t, 6), s, a_rate, P(L_prev, 6), P(geo, G::SIZE), st);
        return nb::make_tuple(lam, step_tuple(st));
    });
    m.def(
        "tick_state_into",
        [](double aux, const In& pw, const In& p, const In& R, const In& geo, Out& X) {
            return tick_state_into(aux, P(pw, 3), P(p, 3), P(R, 9), P(geo, G::SIZE), P(X, X_SIZE));
        },
        "aux"_a, "pw"_a, "p"_a, "R"_a, "geo"_a, "X"_a.noconvert());
    m.def(
        "prepare_qp",
        [](Out& X, const In& t, nb::handle valid, const In& acc, nb::handle use_acc, double dt, Out& A, Out& lb_qp,
           Out& ub_qp, Out& C, Out& c_lo, Out& c_hi, nb::handle hard) {
            bool h = truth(hard), ua = truth(use_acc);
            return prepare_qp(P(X, X_SIZE), P(t, 6), truth(valid), ua ? P(acc, 28) : acc.data(), ua, dt,
                              P(A, h ? 56 : 48), P(lb_qp, 7), P(ub_qp, 7), P(C, 8), P(c_lo, 1), P(c_hi, 1), h);
        },
        "X"_a.noconvert(), "t"_a, "valid"_a, "acc"_a, "use_acc"_a, "dt"_a, "A"_a.noconvert(), "lb_qp"_a.noconvert(),
        "ub_qp"_a.noconvert(), "C"_a.noconvert(), "c_lo"_a.noconvert(), "c_hi"_a.noconvert(), "hard"_a);
    m.def(
        "accept_into",
        [](const In& t, const In& z, const In& geo, double dt, nb::handle valid, Out& X, Out& delta_out) {
            Accept r = accept_into(P(t, 6), P(z, 8), P(geo, G::SIZE), dt, truth(valid), P(X, X_SIZE),
                                   P(delta_out, 6));
            return std::make_tuple(r.ok, r.s, r.a_rate, r.code);
        },
        "t"_a, "z"_a, "geo"_a, "dt"_a, "valid"_a, "X"_a.noconvert(), "delta_out"_a.noconvert());
    m.def(
        "met_accept",
        [](const In& H, const In& g, const In& A, const In& lb, const In& ub, const In& C, double yl, double yu,
           nb::handle hard, Out& x, Out& y, Out& zm, const In& t, const In& geo, double dt, nb::handle valid, Out& X,
           Out& delta_out) {
            bool h = truth(hard);
            if (!qp_met(P(H, 64), P(g, 8), P(A, h ? 56 : 48), P(lb, 8), P(ub, 8), P(C, 8), yl, yu, h, P(x, 8),
                        P(y, h ? 7 : 6), P(zm, 9)))
                return std::make_tuple(false, false, 0.0, 0.0, -1);
            Accept r = accept_into(P(t, 6), x.data(), P(geo, G::SIZE), dt, truth(valid), P(X, X_SIZE),
                                   P(delta_out, 6));
            return std::make_tuple(true, r.ok, r.s, r.a_rate, r.code);
        },
        "H"_a, "g"_a, "A"_a, "lb"_a, "ub"_a, "C"_a, "yl"_a, "yu"_a, "hard"_a, "x"_a.noconvert(), "y"_a.noconvert(),
        "zm"_a.noconvert(), "t"_a, "geo"_a, "dt"_a, "valid"_a, "X"_a.noconvert(), "delta_out"_a.noconvert());
    m.def(
        "store_pose",
        [](Out& X, const In& pw, const In& Rw, const In& p, const In& R) {
            store_pose(P(X, X_SIZE), P(pw, 3), P(Rw, 9), P(p, 3), P(R, 9));
        },
        "X"_a.noconvert(), "pw"_a, "Rw"_a, "p"_a, "R"_a);
    m.def("qp_feasible", [](const In& A, const In& lb, const In& ub, const In& C, double yl, double yu,
                            nb::handle hard, double tol) {
        bool h = truth(hard);
        return qp_feasible(P(A, h ? 56 : 48), P(lb, 8), P(ub, 8), P(C, 8), yl, yu, h, tol);
    });
    m.def(
        "qp_met",
        [](const In& H, const In& g, const In& A, const In& lb, const In& ub, const In& C, double yl, double yu,
           nb::handle hard, Out& x, Out& y, Out& z) {
            bool h = truth(hard);
            return qp_met(P(H, 64), P(g, 8), P(A, h ? 56 : 48), P(lb, 8), P(ub, 8), P(C, 8), yl, yu, h, P(x, 8),
                          P(y, h ? 7 : 6), P(z, 9));
        },
        "H"_a, "g"_a, "A"_a, "lb"_a, "ub"_a, "C"_a, "yl"_a, "yu"_a, "hard"_a, "x"_a.noconvert(), "y"_a.noconvert(),
        "z"_a.noconvert());

    // --- the bodies and their contact -----------------------------------------------------------------
    m.def("body_wrench", [](const In& pi, const In& R_0S, const In& v, const In& a, const In& g) {
        double out[6];
        body_wrench(P(pi, 10), P(R_0S, 9), P(v, 6), P(a, 6), P(g, 3), out);
        return array(out, {6});
    });
    m.def("body_step", [](const In& c, const In& v, const In& R, const In& L, const In& Iinv, double mass,
                          const In& W, const In& Phi, const In& Gam, const In& origin, double h) {
        double c1[3], v1[3], R1[9], L1[3];
        body_step(P(c, 3), P(v, 3), P(R, 9), P(L, 3), P(Iinv, 9), mass, P(W, 6), P(Phi, 36), P(Gam, 18),
                  P(origin, 3), h, c1, v1, R1, L1);
        return nb::make_tuple(array(c1, {3}), array(v1, {3}), array(R1, {3, 3}), array(L1, {3}));
    });
    m.def("pair_kinematics", [](const In& tip, const In& face, const In& normal, double half, const In& ca,
                                const In& Ra, const In& va, const In& wa, const In& cb, const In& Rb, const In& vb,
                                const In& wb) {
        PairState s;
        pair_kinematics(face_of(tip, face, normal, half), P(ca, 3), P(Ra, 9), P(va, 3), P(wa, 3),
                        P(cb, 3), P(Rb, 9), P(vb, 3), P(wb, 3), s);
        return pair_tuple(s);
    });
    m.def("pair_state", [](const In& tip, const In& face, const In& normal, double half, const In& ca, const In& Ra,
                           const In& va, const In& La, const In& Iia, const In& cb, const In& Rb, const In& vb,
                           const In& Lb, const In& Iib) {
        PairState s;
        pair_state(face_of(tip, face, normal, half), P(ca, 3), P(Ra, 9), P(va, 3), P(La, 3),
                   P(Iia, 9), P(cb, 3), P(Rb, 9), P(vb, 3), P(Lb, 3), P(Iib, 9), s);
        return pair_tuple(s);
    });
    m.def(
        "pair_units",
        [](const In& tip, const In& face, const In& normal, double half, const In& ca, const In& Ra, const In& va,
           const In& La, const In& Iia, const In& cb, const In& Rb, const In& vb, const In& Lb, const In& Iib,
           Out& U) {
            PairState s;
            pair_state(face_of(tip, face, normal, half), P(ca, 3), P(Ra, 9), P(va, 3), P(La, 3),
                       P(Iia, 9), P(cb, 3), P(Rb, 9), P(vb, 3), P(Lb, 3), P(Iib, 9), s);
            double* u = P(U, 12);
            for (int i = 0; i < 6; ++i) {
                u[i] = s.Ua[i];
                u[6 + i] = s.Ub[i];
            }
            return std::make_tuple(s.d, s.dd, s.inside);
        },
        "tip"_a, "face"_a, "normal"_a, "half"_a, "ca"_a, "Ra"_a, "va"_a, "La"_a, "Iia"_a, "cb"_a, "Rb"_a, "vb"_a,
        "Lb"_a, "Iib"_a, "U"_a.noconvert());
    m.def(
        "pair_step_held_into",
        [](Out& ca, Out& va, Out& Ra, Out& La, const In& Iia, double ma, Out& cb, Out& vb, Out& Rb, Out& Lb,
           const In& Iib, double mb, const In& Wa, const In& Wb, double f, const In& U, const In& Phi, const In& Gam,
           const In& origin, double h, const In& tip, const In& face, const In& normal, double half,
           nb::handle want_d) {
            Body a = body(ca, va, Ra, La, Iia, ma), b = body(cb, vb, Rb, Lb, Iib, mb);
            const double* u = P(U, 12);
            double fa, fb;
            pair_step_held(a, b, P(Wa, 6), P(Wb, 6), f, u, u + 6, P(Phi, 36), P(Gam, 18), P(origin, 3), h, &fa, &fb);
            double d = NAN;
            if (truth(want_d)) {
                PairState s;
                pair_state(face_of(tip, face, normal, half), a.c, a.R, a.v, a.L, a.Iinv, b.c, b.R,
                           b.v, b.L, b.Iinv, s);
                d = s.d;
            }
            return std::make_tuple(fa, fb, d);
        },
        "ca"_a.noconvert(), "va"_a.noconvert(), "Ra"_a.noconvert(), "La"_a.noconvert(), "Iia"_a, "ma"_a,
        "cb"_a.noconvert(), "vb"_a.noconvert(), "Rb"_a.noconvert(), "Lb"_a.noconvert(), "Iib"_a, "mb"_a, "Wa"_a,
        "Wb"_a, "f"_a, "U"_a, "Phi"_a, "Gam"_a, "origin"_a, "h"_a, "tip"_a, "face"_a, "normal"_a, "half"_a,
        "want_d"_a);
    m.def(
        "pair_advance_held",
        [](const In& tip, const In& face, const In& normal, double half, Out& ca, Out& va, Out& Ra, Out& La,
           const In& Iia, double ma, Out& cb, Out& vb, Out& Rb, Out& Lb, const In& Iib, double mb, const In& Wa,
           const In& Wb, double f, nb::handle ready, double meeting, double margin, const In& Phi, const In& Gam,
           const In& origin, double h, Out& U) {
            Body a = body(ca, va, Ra, La, Iia, ma), b = body(cb, vb, Rb, Lb, Iib, mb);
            double fa, fb;
            bool stepped = pair_advance_held(face_of(tip, face, normal, half), a, b, P(Wa, 6),
                                             P(Wb, 6), f, truth(ready), meeting, margin, P(Phi, 36), P(Gam, 18),
                                             P(origin, 3), h, P(U, 15), &fa, &fb);
            return std::make_tuple(stepped, fa, fb);
        },
        "tip"_a, "face"_a, "normal"_a, "half"_a, "ca"_a.noconvert(), "va"_a.noconvert(), "Ra"_a.noconvert(),
        "La"_a.noconvert(), "Iia"_a, "ma"_a, "cb"_a.noconvert(), "vb"_a.noconvert(), "Rb"_a.noconvert(),
        "Lb"_a.noconvert(), "Iib"_a, "mb"_a, "Wa"_a, "Wb"_a, "f"_a, "ready"_a, "meeting"_a, "margin"_a, "Phi"_a,
        "Gam"_a, "origin"_a, "h"_a, "U"_a.noconvert());
    m.def("substep_pair", [](const In& ca, const In& va, const In& Ra, const In& La, const In& Iia, double ma,
                             const In& cb, const In& vb, const In& Rb, const In& Lb, const In& Iib, double mb,
                             const In& held_a, const In& held_b, const In& tip, const In& face, const In& normal,
                             double half, const In& theta, const In& Phi_h, const In& Gam_h, const In& Phi_2,
                             const In& Gam_2, const In& origin, double h, int n) {
        // (the bodies' arrays are left as they are: the states after the sub-steps are new arrays)
        double c1[3], v1[3], R1[9], L1[3], c2[3], v2[3], R2[9], L2[3], mean[6];
        std::copy(P(ca, 3), ca.data() + 3, c1);
        std::copy(P(va, 3), va.data() + 3, v1);
        std::copy(P(Ra, 9), Ra.data() + 9, R1);
        std::copy(P(La, 3), La.data() + 3, L1);
        std::copy(P(cb, 3), cb.data() + 3, c2);
        std::copy(P(vb, 3), vb.data() + 3, v2);
        std::copy(P(Rb, 9), Rb.data() + 9, R2);
        std::copy(P(Lb, 3), Lb.data() + 3, L2);
        Body a{c1, v1, R1, L1, P(Iia, 9), ma}, b{c2, v2, R2, L2, P(Iib, 9), mb};
        substep_pair(a, b, P(held_a, 6), P(held_b, 6), face_of(tip, face, normal, half), P(theta, MODEL_SIZE),
                     P(Phi_h, 36), P(Gam_h, 18), P(Phi_2, 36), P(Gam_2, 18), P(origin, 3), h, n, mean);
        return nb::make_tuple(array(c1, {3}), array(v1, {3}), array(R1, {3, 3}), array(L1, {3}), array(c2, {3}),
                              array(v2, {3}), array(R2, {3, 3}), array(L2, {3}), array(mean, {6}));
    });
    m.def("body_energy", [](double mass, const In& v, const In& R, const In& Iinv, const In& L) {
        return body_energy(mass, P(v, 3), P(R, 9), P(Iinv, 9), P(L, 3));
    });
    m.def("plate_twist", [](const In& R_B, const In& c_B, const In& R_0L, const In& p_0L, const In& R_BP,
                            const In& p_BP, const In& pw, const In& Rw, double dt) {
        double out[6];
        plate_twist(P(R_B, 9), P(c_B, 3), P(R_0L, 9), P(p_0L, 3), P(R_BP, 9), P(p_BP, 3), P(pw, 3), P(Rw, 9), dt, out);
        return array(out, {6});
    });
    m.def(
        "plate_twist_into",
        [](const In& R_B, const In& c_B, const In& R_0L, const In& p_0L, const In& R_BP, const In& p_BP, const In& pw,
           const In& Rw, double dt, Out& out) {
            plate_twist(P(R_B, 9), P(c_B, 3), P(R_0L, 9), P(p_0L, 3), P(R_BP, 9), P(p_BP, 3), P(pw, 3), P(Rw, 9), dt,
                        P(out, 6));
        },
        "R_B"_a, "c_B"_a, "R_0L"_a, "p_0L"_a, "R_BP"_a, "p_BP"_a, "pw"_a, "Rw"_a, "dt"_a, "out"_a.noconvert());
    m.def(
        "model_force", [](const In& theta, double s, double ds) { return model_force(P(theta, MODEL_SIZE), s, ds); },
        "theta"_a, "s"_a, "ds"_a);
    m.def(
        "law_force", [](const In& law, double d, double dd, double v0) { return law_force(P(law, LAW_SIZE), d, dd, v0); },
        "law"_a, "d"_a, "dd"_a, "v0"_a = 0.0);

    // --- the servo and the commanded history --------------------------------------------------------------
    m.def("servo_step_matrix", [](double lag, double omega, double zeta, double h) {
        double M[16];
        servo_step_matrix(lag, omega, zeta, h, M);
        return array(M, {4, 4});
    });
    m.def(
        "servo_steady", [](double lag, double omega, double zeta, double r, Out& z) {
            servo_steady(lag, omega, zeta, r, P(z, 3));
        },
        "lag"_a, "omega"_a, "zeta"_a, "r"_a, "z"_a.noconvert());
    m.def("servo_output", [](double omega, const In& z) { return servo_output(omega, P(z, 2)); });
    m.def(
        "dropped", [](Out& B, int head, int width, int64_t k) { return dropped(P(B, head + 1), B.size(), head, width, k); },
        "B"_a.noconvert(), "head"_a, "width"_a, "k"_a);
    m.def(
        "cmd_push",
        [](Out& B, double t, const In& R, const In& p, const In& q) {
            return cmd_push(P(B, M_T + 1), B.size(), t, P(R, 9), P(p, 3), P(q, 7));
        },
        "B"_a.noconvert(), "t"_a, "R"_a, "p"_a, "q"_a);
    m.def(
        "cmd_motion",
        [](Out& B, double t, double dt, Out& out) { cmd_motion(P(B, M_T + 1), B.size(), t, dt, P(out, MOTION_SIZE)); },
        "B"_a.noconvert(), "t"_a, "dt"_a, "out"_a.noconvert());

    // --- the emulated lab -------------------------------------------------------------------------------
    m.def(
        "emulate_unit",
        [](const In& q, double t, Out& st, const In& geo, const In& cst) {
            return emulate_unit(P(q, 7), t, P(st, U_SIZE), P(geo, G::SIZE), P(cst, C_SIZE));
        },
        "q"_a, "t"_a, "st"_a.noconvert(), "geo"_a, "cst"_a);
    m.def(
        "axes_push", [](Out& B, double t, const In& q) { return axes_push(P(B, A_T + 8), B.size(), t, P(q, 7)); },
        "B"_a.noconvert(), "t"_a, "q"_a);
    m.def(
        "axes_push_counts",
        [](Out& B, double t, const Any& counts, const In& cst) {
            double c[7], q[7];
            read_numbers(counts, c, 7, "counts");
            const double* k = P(cst, C_SIZE);
            from_counts(c, 7, k + C_ZERO, k + C_CPU, q);
            return axes_push(P(B, A_T + 8), B.size(), t, q);
        },
        "B"_a.noconvert(), "t"_a, "counts"_a, "cst"_a);
    m.def(
        "axes_stream",
        [](Out& B, double t, double extrapolate, Out& u, Out& r) {
            axes_stream(P(B, A_T + 8), B.size(), t, extrapolate, P(u, 7), P(r, 7));
        },
        "B"_a.noconvert(), "t"_a, "extrapolate"_a, "u"_a.noconvert(), "r"_a.noconvert());
    m.def(
        "axes_reached",
        [](Out& B, double t, const In& servo, double extrapolate, const In& acc, nb::handle use_acc, Out& out) {
            bool ua = truth(use_acc);
            axes_reached(P(B, A_T + 8), B.size(), t, P(servo, SERVO_AXES), extrapolate, ua ? P(acc, 7) : acc.data(), ua,
                         P(out, 7));
        },
        "B"_a.noconvert(), "t"_a, "servo"_a, "extrapolate"_a, "acc"_a, "use_acc"_a, "out"_a.noconvert());
    m.def(
        "axes_replay",
        [](Out& B, const In& times, const In& servo, Out& out) {
            size_t n = times.size();
            axes_replay(P(B, A_T + 8), B.size(), times.data(), n, P(servo, SERVO_AXES), P(out, 7 * n));
        },
        "B"_a.noconvert(), "times"_a, "servo"_a, "out"_a.noconvert());
    m.def(
        "servo_replay",
        [](const In& T, const In& U, const In& S, double delay, const In& servo, Out& out) {
            size_t n = T.size(), m = S.size();
            servo_replay(T.data(), P(U, n), n, S.data(), m, delay, P(servo, 3), P(out, m));
        },
        "T"_a, "U"_a, "S"_a, "delay"_a, "servo"_a, "out"_a.noconvert());
    m.def(
        "emulate_contact",
        [](double t, const In& stc, const In& stt, const In& k, Out& prev, Out& out) {
            emulate_contact(t, P(stc, U_SIZE), P(stt, U_SIZE), P(k, K_SIZE), P(prev, CONTACT_STATE), P(out, 14));
        },
        "t"_a, "stc"_a, "stt"_a, "k"_a, "prev"_a.noconvert(), "out"_a.noconvert());
    m.def(
        "emulate_pair",
        [](double t, Out& Bc, const In& servo_c, double ext_c, const In& acc_c, nb::handle use_c, Out& stc,
           const In& geoc, const In& cstc, Out& Bt, const In& servo_t, double ext_t, const In& acc_t,
           nb::handle use_t, Out& stt, const In& geot, const In& cstt, const In& k, Out& prev, nb::handle contact,
           Out& out, const In& noise, nb::handle noisy, const In& sd, const In& resolution, const In& bias_c,
           const In& bias_t, I64& counts_c, I64& counts_t, Out& wrench_c, Out& wrench_t) {
            bool uc = truth(use_c), ut = truth(use_t), ny = truth(noisy);
            LabSide c{P(Bc, A_T + 8), Bc.size(), P(servo_c, SERVO_AXES), ext_c, uc ? P(acc_c, 7) : acc_c.data(), uc,
                      P(stc, U_SIZE), P(geoc, G::SIZE), P(cstc, C_SIZE)};
            LabSide g{P(Bt, A_T + 8), Bt.size(), P(servo_t, SERVO_AXES), ext_t, ut ? P(acc_t, 7) : acc_t.data(), ut,
                      P(stt, U_SIZE), P(geot, G::SIZE), P(cstt, C_SIZE)};
            return emulate_pair(t, c, g, P(k, K_SIZE), P(prev, CONTACT_STATE), truth(contact), P(out, 14), P(noise, NOISE_SIZE),
                                ny, ny ? P(sd, 6) : sd.data(), ny ? P(resolution, 6) : resolution.data(),
                                P(bias_c, 6), P(bias_t, 6), P(counts_c, 7), P(counts_t, 7), P(wrench_c, 6),
                                P(wrench_t, 6));
        },
        "t"_a, "Bc"_a.noconvert(), "servo_c"_a, "ext_c"_a, "acc_c"_a, "use_c"_a, "stc"_a.noconvert(), "geoc"_a,
        "cstc"_a, "Bt"_a.noconvert(), "servo_t"_a, "ext_t"_a, "acc_t"_a, "use_t"_a, "stt"_a.noconvert(), "geot"_a,
        "cstt"_a, "k"_a, "prev"_a.noconvert(), "contact"_a, "out"_a.noconvert(), "noise"_a, "noisy"_a, "sd"_a,
        "resolution"_a, "bias_c"_a, "bias_t"_a, "counts_c"_a.noconvert(), "counts_t"_a.noconvert(),
        "wrench_c"_a.noconvert(), "wrench_t"_a.noconvert());

    // --- the loop's reading ----------------------------------------------------------------------------
    m.def(
        "sense_unit",
        [](const In& q, Out& st, const In& geo, const In& cst, const In& F_S, const In& v, const In& a,
           const In& bias, const In& com_S, const In& R_B, Out& out) {
            return sense_unit(P(q, 7), P(st, U_SIZE), P(geo, G::SIZE), P(cst, C_SIZE), P(F_S, 6), P(v, 6), P(a, 6),
                              P(bias, 6), P(com_S, 3), P(R_B, 9), P(out, 12), out.size());
        },
        "q"_a, "st"_a.noconvert(), "geo"_a, "cst"_a, "F_S"_a, "v"_a, "a"_a, "bias"_a, "com_S"_a, "R_B"_a,
        "out"_a.noconvert());
    m.def(
        "leg_forces_unit",
        [](const In& st, const In& geo, const In& cst, const In& Rw, const In& v, const In& a, const In& F_S,
           Out& out) {
            leg_forces_unit(P(st, U_SIZE), P(geo, G::SIZE), P(cst, C_SIZE), P(Rw, 9), P(v, 6), P(a, 6), P(F_S, 6),
                            P(out, 6));
        },
        "st"_a, "geo"_a, "cst"_a, "Rw"_a, "v"_a, "a"_a, "F_S"_a, "out"_a.noconvert());
    m.def(
        "sense_side",
        [](const Any& counts, const In& F_S, double t, double dt, Out& st, const In& geo, const In& cst, Out& B,
           const In& bias, const In& com_S, const In& R_B, Out& out) {
            double c[7];
            read_numbers(counts, c, 7, "counts");
            return sense_side(sense_args(c, F_S, st, geo, cst, B, bias, com_S, R_B, out), t, dt);
        },
        "counts"_a, "F_S"_a, "t"_a, "dt"_a, "st"_a.noconvert(), "geo"_a, "cst"_a, "B"_a.noconvert(), "bias"_a,
        "com_S"_a, "R_B"_a, "out"_a.noconvert());
    m.def(
        "measure_pair",
        [](const In& stc, const In& stt, const In& Fc, const In& Ft, const In& k, Out& out) {
            measure_pair(P(stc, U_SIZE), P(stt, U_SIZE), P(Fc, 3), P(Ft, 3), P(k, K_SIZE), P(out, 5));
        },
        "stc"_a, "stt"_a, "Fc"_a, "Ft"_a, "k"_a, "out"_a.noconvert());
    m.def(
        "sense_pair",
        [](const Any& cc, const In& Fc, const Any& ct, const In& Ft, double t, double dt, Out& stc, const In& geoc,
           const In& cstc, Out& Bc, const In& biasc, const In& comc, const In& RBc, Out& outc, Out& stt,
           const In& geot, const In& cstt, Out& Bt, const In& biast, const In& comt, const In& RBt, Out& outt,
           const In& k, Out& m_) {
            double qc[7], qt[7];
            read_numbers(cc, qc, 7, "cc");
            read_numbers(ct, qt, 7, "ct");
            return sense_pair(sense_args(qc, Fc, stc, geoc, cstc, Bc, biasc, comc, RBc, outc),
                              sense_args(qt, Ft, stt, geot, cstt, Bt, biast, comt, RBt, outt), t, dt, P(k, K_SIZE),
                              P(m_, 5));
        },
        "cc"_a, "Fc"_a, "ct"_a, "Ft"_a, "t"_a, "dt"_a, "stc"_a.noconvert(), "geoc"_a, "cstc"_a, "Bc"_a.noconvert(),
        "biasc"_a, "comc"_a, "RBc"_a, "outc"_a.noconvert(), "stt"_a.noconvert(), "geot"_a, "cstt"_a,
        "Bt"_a.noconvert(), "biast"_a, "comt"_a, "RBt"_a, "outt"_a.noconvert(), "k"_a, "m"_a.noconvert());
    m.def(
        "sense_log_pair",
        [](const Any& cc, const In& Fc, const Any& ct, const In& Ft, const Any& loc, const Any& hic, const Any& lot,
           const Any& hit, double t, double dt, Out& stc, const In& geoc, const In& cstc, Out& Bc, const In& biasc,
           const In& comc, const In& RBc, Out& outc, Out& stt, const In& geot, const In& cstt, Out& Bt,
           const In& biast, const In& comt, const In& RBt, Out& outt, const In& k, Out& m_, Out& row, const In& ca,
           const In& va, const In& Ra, const In& La, const In& Iia, double ma, const In& cb, const In& vb,
           const In& Rb, const In& Lb, const In& Iib, double mb, int64_t at_energy) {
            double qc[7], qt[7], lc[7], hc[7], lt[7], ht[7];
            read_numbers(cc, qc, 7, "cc");
            read_numbers(ct, qt, 7, "ct");
            read_numbers(loc, lc, 7, "loc");
            read_numbers(hic, hc, 7, "hic");
            read_numbers(lot, lt, 7, "lot");
            read_numbers(hit, ht, 7, "hit");
            if (!(sample_ok(Fc.data(), Fc.size(), qc, lc, hc, 7) && sample_ok(Ft.data(), Ft.size(), qt, lt, ht, 7)))
                return -1;
            int failed = sense_pair(sense_args(qc, Fc, stc, geoc, cstc, Bc, biasc, comc, RBc, outc),
                                    sense_args(qt, Ft, stt, geot, cstt, Bt, biast, comt, RBt, outt), t, dt,
                                    P(k, K_SIZE), P(m_, 5));
            if (failed) return failed;
            log_bodies(row, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, at_energy);
            return 0;
        },
        "cc"_a, "Fc"_a, "ct"_a, "Ft"_a, "loc"_a, "hic"_a, "lot"_a, "hit"_a, "t"_a, "dt"_a, "stc"_a.noconvert(),
        "geoc"_a, "cstc"_a, "Bc"_a.noconvert(), "biasc"_a, "comc"_a, "RBc"_a, "outc"_a.noconvert(),
        "stt"_a.noconvert(), "geot"_a, "cstt"_a, "Bt"_a.noconvert(), "biast"_a, "comt"_a, "RBt"_a,
        "outt"_a.noconvert(), "k"_a, "m"_a.noconvert(), "row"_a.noconvert(), "ca"_a, "va"_a, "Ra"_a, "La"_a, "Iia"_a,
        "ma"_a, "cb"_a, "vb"_a, "Rb"_a, "Lb"_a, "Iib"_a, "mb"_a, "at_energy"_a);
    m.def("sample_ok", [](const In& w, const Any& fb, const Any& lo, const Any& hi) {
        size_t n = vector_size(fb);
        if (n > 16) throw std::invalid_argument("fb: more than 16 counts");
        double q[16], l[16], h[16];
        read_numbers(fb, q, n, "fb");
        read_numbers(lo, l, n, "lo");
        read_numbers(hi, h, n, "hi");
        return sample_ok(w.data(), w.size(), q, l, h, n);
    });
    m.def(
        "log_attitudes",
        [](Out& row, int64_t at, const In& Ra, const In& La, const In& Iia, const In& Rb, const In& Lb,
           const In& Iib) {
            if (at < 0 || static_cast<size_t>(at + 14) > row.size())
                throw std::invalid_argument("at: the attitudes do not fit in the row");
            log_attitudes(row.data(), at, P(Ra, 9), P(La, 3), P(Iia, 9), P(Rb, 9), P(Lb, 3), P(Iib, 9));
        },
        "row"_a.noconvert(), "at"_a, "Ra"_a, "La"_a, "Iia"_a, "Rb"_a, "Lb"_a, "Iib"_a);
    m.def(
        "log_pair",
        [](Out& row, const In& ca, const In& va, const In& Ra, const In& La, const In& Iia, double ma, const In& cb,
           const In& vb, const In& Rb, const In& Lb, const In& Iib, double mb, int64_t at_energy) {
            log_bodies(row, ca, va, Ra, La, Iia, ma, cb, vb, Rb, Lb, Iib, mb, at_energy);
        },
        "row"_a.noconvert(), "ca"_a, "va"_a, "Ra"_a, "La"_a, "Iia"_a, "ma"_a, "cb"_a, "vb"_a, "Rb"_a, "Lb"_a, "Iib"_a,
        "mb"_a, "at_energy"_a);
    m.def(
        "side_command",
        [](const In& X, Out& B, double t, const In& lo, const In& hi, double tol, const In& cst, I64& counts, Out& row,
           int64_t at) {
            const double* x = P(X, X_SIZE);
            if (at < 0 || static_cast<size_t>(at + 7) > row.size())
                throw std::invalid_argument("at: the joints do not fit in the row");
            bool full = cmd_push(P(B, M_T + 1), B.size(), t, x + X_RW, x + X_PW, x + X_Q);
            const double* k = P(cst, C_SIZE);
            int64_t first = gate_counts(x + X_Q, 7, P(lo, 7), P(hi, 7), tol, k + C_ZERO, k + C_CPU, P(counts, 7));
            for (int i = 0; i < 7; ++i) row.data()[at + i] = x[X_Q + i];
            return std::make_tuple(first, full);
        },
        "X"_a, "B"_a.noconvert(), "t"_a, "lo"_a, "hi"_a, "tol"_a, "cst"_a, "counts"_a.noconvert(), "row"_a.noconvert(),
        "at"_a);

    // --- the lab runtime's gate and streams ----------------------------------------------------------------
    m.def("first_outside", [](const In& x, const In& lo, const In& hi, double tol) {
        size_t n = x.size();
        return first_outside(x.data(), n, P(lo, n), P(hi, n), tol);
    });
    m.def(
        "gate_counts",
        [](const In& x, const In& lo, const In& hi, double tol, const In& zero, const In& per_unit, I64& counts) {
            size_t n = x.size();
            return gate_counts(x.data(), n, P(lo, n), P(hi, n), tol, P(zero, n), P(per_unit, n), P(counts, n));
        },
        "x"_a, "lo"_a, "hi"_a, "tol"_a, "zero"_a, "per_unit"_a, "counts"_a.noconvert());
    m.def("motion_ok", [](const In& q, const In& q_prev, const In& v_prev, double dt, const In& vlim, const In& alim,
                          const In& lo, const In& hi) {
        size_t n = q.size();
        return motion_ok(q.data(), n, P(q_prev, n), P(v_prev, n), dt, P(vlim, n), P(alim, n), P(lo, n), P(hi, n));
    });
    m.def("following_error", [](const In& q, const In& want, const In& limit) {
        size_t n = q.size();
        int64_t k;
        double worst = following_error(q.data(), n, P(want, n), P(limit, n), &k);
        return std::make_tuple(worst, k);
    });
    m.def(
        "stream_accept",
        [](const In& q, double due, double dt, Out& sq, Out& sv, Out& sa, const In& zero, const In& per_unit,
           I64& counts, Out& ht, Out& hq, I64& ring) {
            size_t n = q.size(), N = ht.size();
            if (hq.ndim() != 2 || hq.shape(0) != N || hq.shape(1) != n)
                throw std::invalid_argument("hq: needs one row of " + std::to_string(n) + " a time of ht");
            int64_t* r = P(ring, 2);
            if (r[1] < 0 || static_cast<size_t>(r[1]) >= N) throw std::invalid_argument("ring: its next slot is outside");
            stream_accept(q.data(), n, due, dt, P(sq, n), P(sv, n), P(sa, n), P(zero, n), P(per_unit, n),
                          P(counts, n), ht.data(), hq.data(), N, r);
        },
        "q"_a, "due"_a, "dt"_a, "sq"_a.noconvert(), "sv"_a.noconvert(), "sa"_a.noconvert(), "zero"_a, "per_unit"_a,
        "counts"_a.noconvert(), "ht"_a.noconvert(), "hq"_a.noconvert(), "ring"_a.noconvert());
    m.def(
        "stream_at",
        [](double t, const In& ht, const In& hq, const I64& ring, Out& out) {
            size_t N = ht.size(), w = out.size();
            if (hq.size() != N * w) throw std::invalid_argument("hq: needs one row of out's size a time of ht");
            return stream_at(t, ht.data(), hq.data(), N, w, P(ring, 2), out.data());
        },
        "t"_a, "ht"_a, "hq"_a, "ring"_a, "out"_a.noconvert());
    m.def(
        "stream_error",
        [](double t, const In& ht, const In& hq, const I64& ring, const In& q, const In& limit, Out& want) {
            size_t N = ht.size(), w = want.size();
            if (hq.size() != N * w) throw std::invalid_argument("hq: needs one row of want's size a time of ht");
            if (!stream_at(t, ht.data(), hq.data(), N, w, P(ring, 2), want.data()))
                return std::make_tuple(false, 0.0, int64_t(-1));
            int64_t k;
            double worst = following_error(P(q, w), w, want.data(), P(limit, w), &k);
            return std::make_tuple(true, worst, k);
        },
        "t"_a, "ht"_a, "hq"_a, "ring"_a, "q"_a, "limit"_a, "want"_a.noconvert());
    m.def("first_at_range", [](const In& w, const In& tol) {
        size_t n = w.size();
        return first_at_range(w.data(), n, P(tol, n));
    });
    m.def("to_counts", [](const In& q, const In& zero, const In& per_unit) {
        size_t n = q.size();
        if (n > 64) throw std::invalid_argument("q: more than 64 positions");
        int64_t c[64];
        counts_into(q.data(), n, P(zero, n), P(per_unit, n), c);
        return array_i64(c, n);
    });
    m.def("from_counts", [](const Any& c, const In& zero, const In& per_unit) {
        size_t n = vector_size(c);
        if (n > 64) throw std::invalid_argument("c: more than 64 counts");
        double x[64];
        read_numbers(c, x, n, "c");
        from_counts(x, n, P(zero, n), P(per_unit, n), x);
        return array(x, {n});
    });

    // --- the zero-g side's streaming estimate ---------------------------------------------------------------
    m.def(
        "stream_compensate",
        [](Out& buf, const In& W, long count, const In& p, const In& q, const In& F_S, const In& q_ps, const In& X,
           const In& pi, const In& g, const In& bias, double tol) -> nb::object {
            if (buf.ndim() != 2 || buf.shape(1) != 7 || buf.shape(0) < 2)
                throw std::invalid_argument("buf: needs n >= 2 rows of 7");
            size_t n = buf.shape(0);
            double out[6];
            if (stream_compensate(buf.data(), n, P(W, 3 * n), count, p.data(), vector_size(p), q.data(), vector_size(q),
                                  F_S.data(), vector_size(F_S), P(q_ps, 4), P(X, 36), P(pi, 10), P(g, 3), P(bias, 6), tol, out))
                return nb::none();
            return array(out, {6});
        },
        "buf"_a.noconvert(), "W"_a, "count"_a, "p"_a, "q"_a, "F_S"_a, "q_ps"_a, "X"_a, "pi"_a, "g"_a, "bias"_a,
        "tol"_a);
    m.def("regressor_batch", [](const In& v, const In& a) {
        size_t n = v.size() / 6;
        if (v.size() != 6 * n || a.size() != 6 * n) throw std::invalid_argument("v, a: need n x 6 values each");
        double* Y;
        nb::object o = empty_array<double, NPY_DOUBLE>({n, 6, 10}, &Y);
        {
            nb::gil_scoped_release unlocked;
            regressor_batch(v.data(), a.data(), n, Y);
        }
        return o;
    });
    m.def(
        "stream_step",
        [](Out& buf, const In& W, long count, const In& p, const In& q, const In& q_ps, const In& X) {
            if (buf.ndim() != 2 || buf.shape(1) != 7 || buf.shape(0) < 2)
                throw std::invalid_argument("buf: needs n >= 2 rows of 7");
            size_t n = buf.shape(0);
            double vs[6], as[6], qs[4];
            stream_step(buf.data(), n, P(W, 3 * n), count, P(p, 3), P(q, 4), P(q_ps, 4), P(X, 36), vs, as, qs);
            return nb::make_tuple(array(vs, {6}), array(as, {6}), array(qs, {4}));
        },
        "buf"_a.noconvert(), "W"_a, "count"_a, "p"_a, "q"_a, "q_ps"_a, "X"_a);
}
