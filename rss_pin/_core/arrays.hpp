// The bindings' array arguments, read through NumPy's C API: a float64 array's data pointer in a
// few nanoseconds, where a generic ndarray caster builds a handle for each argument (some 200 ns,
// and a docking tick passes some 200 arrays). In converts what is not a C-contiguous float64 array
// (and keeps the copy alive for the call); Out, the arrays a kernel writes, must already be one,
// and writeable; I64 the same for int64; Any reads a vector of any numeric dtype and strides.
#pragma once

#include <nanobind/nanobind.h>

#define NPY_NO_DEPRECATED_API NPY_2_0_API_VERSION
#include <numpy/arrayobject.h>

#include <cstddef>
#include <cstdint>

namespace rss::py {

template <typename T>
struct View {
    T* ptr = nullptr;
    size_t n = 0;
    int nd = 0;
    size_t dims[4] = {0, 0, 0, 0};
    T* data() const { return ptr; }
    size_t size() const { return n; }
    size_t ndim() const { return static_cast<size_t>(nd); }
    size_t shape(int i) const { return dims[i]; }
    bool fill(PyArrayObject* a) {
        nd = PyArray_NDIM(a);
        if (nd > 4) return false;
        ptr = static_cast<T*>(PyArray_DATA(a));
        n = static_cast<size_t>(PyArray_SIZE(a));
        for (int i = 0; i < nd; ++i) dims[i] = static_cast<size_t>(PyArray_DIM(a, i));
        return true;
    }
};

struct In : View<const double> {};
struct Out : View<double> {};
struct I64 : View<int64_t> {};
struct Any {
    PyArrayObject* a = nullptr;
};

inline bool exact(PyObject* o, int type, bool writeable) {
    if (!PyArray_Check(o)) return false;
    PyArrayObject* a = reinterpret_cast<PyArrayObject*>(o);
    return PyArray_TYPE(a) == type && PyArray_IS_C_CONTIGUOUS(a) && PyArray_ISALIGNED(a) &&
           (!writeable || PyArray_ISWRITEABLE(a)) && PyArray_ISNOTSWAPPED(a);
}

// a C-contiguous float64 copy of o (a new reference), or null (the error cleared) if it has none
inline PyObject* as_float64(PyObject* o) {
    PyObject* c = PyArray_FROMANY(o, NPY_DOUBLE, 0, 0, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED);
    if (!c) PyErr_Clear();
    return c;
}

}  // namespace rss::py

namespace nanobind::detail {

template <>
struct type_caster<rss::py::In> {
    NB_TYPE_CASTER(rss::py::In, const_name("numpy.ndarray[float64]"))
    object keep;  // a converted copy, alive for the call
    bool from_python(handle src, uint32_t flags, cleanup_list*) noexcept {
        PyObject* o = src.ptr();
        if (rss::py::exact(o, NPY_DOUBLE, false)) return value.fill(reinterpret_cast<PyArrayObject*>(o));
        PyObject* c = (flags & cast_flags::convert) ? rss::py::as_float64(o) : nullptr;
        if (!c) return false;
        keep = steal(c);
        return value.fill(reinterpret_cast<PyArrayObject*>(c));
    }
    static handle from_cpp(const rss::py::In&, rv_policy, cleanup_list*) noexcept { return handle(); }
};

template <>
struct type_caster<rss::py::Out> {
    NB_TYPE_CASTER(rss::py::Out, const_name("numpy.ndarray[float64, writeable, C-contiguous]"))
    bool from_python(handle src, uint32_t, cleanup_list*) noexcept {
        PyObject* o = src.ptr();
        return rss::py::exact(o, NPY_DOUBLE, true) && value.fill(reinterpret_cast<PyArrayObject*>(o));
    }
    static handle from_cpp(const rss::py::Out&, rv_policy, cleanup_list*) noexcept { return handle(); }
};

template <>
struct type_caster<rss::py::I64> {
    NB_TYPE_CASTER(rss::py::I64, const_name("numpy.ndarray[int64, writeable, C-contiguous]"))
    bool from_python(handle src, uint32_t, cleanup_list*) noexcept {
        PyObject* o = src.ptr();
        return rss::py::exact(o, NPY_INT64, true) && value.fill(reinterpret_cast<PyArrayObject*>(o));
    }
    static handle from_cpp(const rss::py::I64&, rv_policy, cleanup_list*) noexcept { return handle(); }
};

template <>
struct type_caster<rss::py::Any> {
    NB_TYPE_CASTER(rss::py::Any, const_name("numpy.ndarray"))
    object keep;
    bool from_python(handle src, uint32_t flags, cleanup_list*) noexcept {
        PyObject* o = src.ptr();
        if (PyArray_Check(o)) {
            value.a = reinterpret_cast<PyArrayObject*>(o);
            return true;
        }
        PyObject* c = (flags & cast_flags::convert) ? rss::py::as_float64(o) : nullptr;
        if (!c) return false;
        keep = steal(c);
        value.a = reinterpret_cast<PyArrayObject*>(c);
        return true;
    }
    static handle from_cpp(const rss::py::Any&, rv_policy, cleanup_list*) noexcept { return handle(); }
};

}  // namespace nanobind::detail
