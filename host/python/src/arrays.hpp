// rcs._core's numpy arrays in and out: arguments of one state (shape (n,))
// or a batch of N (shape (N, n)), checked and read through the buffer
// protocol, and the numpy results the bindings fill (core.cpp).
#pragma once

#include <nanobind/nanobind.h>

#include <Eigen/Dense>
#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include "rcs/serial_link.hpp"

namespace rcs_py {

namespace nb = nanobind;
using namespace nb::literals;

// Arrays cross by the buffer protocol: a C-contiguous float64 buffer (numpy's
// default) is read in place; anything else goes through
// numpy.ascontiguousarray(x, dtype=float64) first. Results are numpy.empty
// arrays filled through their buffer. (nanobind's ndarray caster costs several
// microseconds per argument, more than an rne.)
using Out = nb::object;

inline nb::handle numpy_fn(const char* name) {
  // Looked up once and never released: they would outlive the interpreter at exit.
  nb::object f = nb::module_::import_("numpy").attr(name);
  return f.release();
}

// One argument: `size` values per row, one row (batched = false) or `rows`.
struct Arg {
  Py_buffer view{};
  bool has_view = false;
  nb::object keep;  // the converted array, when a conversion was needed
  const double* p = nullptr;
  size_t rows = 1, size = 0;
  bool batched = false;
  Arg() = default;
  Arg(const Arg&) = delete;
  Arg& operator=(const Arg&) = delete;
  Arg(Arg&& o) noexcept { *this = std::move(o); }
  Arg& operator=(Arg&& o) noexcept {
    release();
    view = o.view, has_view = o.has_view, keep = std::move(o.keep), p = o.p, rows = o.rows, size = o.size,
    batched = o.batched;
    o.has_view = false;
    return *this;
  }
  ~Arg() { release(); }
  void release() {
    if (has_view) PyBuffer_Release(&view);
    has_view = false;
  }
  const double* row(size_t i) const { return p + (batched ? i * size : 0); }
};

[[noreturn]] void bad(const char* fn, const std::string& why) { throw nb::value_error((std::string(fn) + ": " + why).c_str()); }

inline std::string shape_str(const Py_buffer& v) {
  std::string s = "(";
  for (int i = 0; i < v.ndim; ++i) s += std::to_string(v.shape[i]) + (i + 1 < v.ndim || v.ndim == 1 ? "," : "");
  return s + ")";
}
inline std::string tail_str(const std::vector<size_t>& tail) {
  std::string s;
  for (size_t i = 0; i < tail.size(); ++i) s += (i ? ", " : "") + std::to_string(tail[i]);
  return s;
}

inline bool is_f64(const Py_buffer& v) {
  const char* f = v.format;
  if (v.itemsize != 8 || !f) return false;
  if (*f == '<' || *f == '=' || *f == '@') ++f;
  return f[0] == 'd' && f[1] == 0;
}

inline bool c_f64_view(PyObject* o, Py_buffer& v) {
  if (!PyObject_CheckBuffer(o)) return false;
  if (PyObject_GetBuffer(o, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
    PyErr_Clear();
    return false;
  }
  if (is_f64(v)) return true;
  PyBuffer_Release(&v);
  return false;
}

// Reads h as shape tail or (N,) + tail and checks its values.
inline Arg get_arg(nb::handle h, const std::vector<size_t>& tail, const char* fn, const char* name) {
  Arg a;
  if (h.is_none()) bad(fn, std::string(name) + " is required");
  if (c_f64_view(h.ptr(), a.view)) {
    a.has_view = true;
  } else {
    static nb::handle asarray = numpy_fn("ascontiguousarray");
    try {
      a.keep = asarray(h, "dtype"_a = "float64");
    } catch (nb::python_error&) {
      bad(fn, std::string(name) + " is not an array of numbers");
    }
    if (!c_f64_view(a.keep.ptr(), a.view)) bad(fn, std::string(name) + " is not an array of numbers");
    a.has_view = true;
  }
  const Py_buffer& v = a.view;
  const size_t nd = static_cast<size_t>(v.ndim), nt = tail.size();
  bool ok = nd == nt || nd == nt + 1;
  for (size_t i = 0; ok && i < nt; ++i) ok = static_cast<size_t>(v.shape[nd - nt + i]) == tail[i];
  if (!ok)
    bad(fn, std::string(name) + " has shape " + shape_str(v) + ", expected (" + tail_str(tail) + (nt == 1 ? "," : "") +
                ") or (N, " + tail_str(tail) + ")");
  a.batched = nd == nt + 1;
  a.rows = a.batched ? static_cast<size_t>(v.shape[0]) : 1;
  a.size = 1;
  for (size_t t : tail) a.size *= t;
  a.p = static_cast<const double*>(v.buf);
  const size_t total = a.rows * a.size;
  for (size_t i = 0; i < total; ++i)
    if (!std::isfinite(a.p[i]))
      bad(fn, std::string(name) + " has a NaN or infinite value" +
                  (a.batched ? " (row " + std::to_string(i / a.size) + ")" : std::string()));
  if (a.batched && a.rows == 0) bad(fn, std::string(name) + " is an empty batch");
  return a;
}

// The batch size shared by the batched arguments (0: none is batched).
inline size_t batch_of(const char* fn, std::initializer_list<const Arg*> args) {
  size_t N = 0;
  for (const Arg* a : args)
    if (a && a->batched) {
      if (N && a->rows != N) bad(fn, "batched arguments have different lengths (" + std::to_string(N) + " and " +
                                         std::to_string(a->rows) + ")");
      N = a->rows;
    }
  return N;
}

// A new numpy array of shape (N,) + tail (or tail when N == 0).
struct OutBuf {
  double* p;
  size_t size;
  nb::object arr;
};
inline OutBuf new_out(size_t N, std::initializer_list<size_t> tail) {
  static nb::handle empty = numpy_fn("empty");
  PyObject* shape = PyTuple_New(static_cast<Py_ssize_t>(tail.size() + (N ? 1 : 0)));
  Py_ssize_t k = 0;
  size_t size = 1;
  if (N) PyTuple_SET_ITEM(shape, k++, PyLong_FromSize_t(N));
  for (size_t t : tail) PyTuple_SET_ITEM(shape, k++, PyLong_FromSize_t(t)), size *= t;
  nb::object arr = nb::steal(PyObject_CallOneArg(empty.ptr(), shape));
  Py_DECREF(shape);
  if (!arr.is_valid()) throw nb::python_error();
  Py_buffer v;
  if (PyObject_GetBuffer(arr.ptr(), &v, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) != 0) throw nb::python_error();
  double* p = static_cast<double*>(v.buf);  // owned by arr
  PyBuffer_Release(&v);
  return {p, size, std::move(arr)};
}

template <class V>
void put_vec(double* o, const V& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) o[i] = v(i);
}
template <class M>
void put_mat(double* o, const M& m) {  // row-major, as numpy's C order
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) o[r * m.cols() + c] = m(r, c);
}
inline rcs::VecN vec_n(const double* p, int n) { return Eigen::Map<const Eigen::VectorXd>(p, n); }
inline Eigen::Matrix4d mat4(const double* p) { return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(p); }

// f(row i of each arg) -> VecN of length n, batched.
template <class F>
Out map_vec(size_t N, size_t width, F&& f) {
  OutBuf o = new_out(N, {width});
  for (size_t i = 0; i < (N ? N : 1); ++i) put_vec(o.p + i * o.size, f(i));
  return o.arr;
}
template <class F>
Out map_mat(size_t N, size_t rows, size_t cols, F&& f) {
  OutBuf o = new_out(N, {rows, cols});
  for (size_t i = 0; i < (N ? N : 1); ++i) put_mat(o.p + i * o.size, f(i));
  return o.arr;
}

}  // namespace rcs_py
