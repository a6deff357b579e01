// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: NumPy (or DLPack, or torch) arrays in, owning NumPy arrays out, and the Python exceptions.
#pragma once

#include <acttok/core/error.hpp>
#include <acttok/core/types.hpp>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <cstdint>
#include <string_view>
#include <vector>

namespace acttok::python {

namespace nb = nanobind;

/// Any CPU array nanobind can read in place: NumPy arrays, buffer-protocol objects, DLPack producers.
using any_array = nb::ndarray<nb::ro, nb::device::cpu>;

/// A row-major view whose rows are contiguous: what a C-contiguous array (or a slice of one) is read through
/// without a copy, and what binds to the headers' Eigen::Ref parameters without one.
template <class S>
using rows_map = Eigen::Map<const matrix<S>, Eigen::Unaligned, Eigen::OuterStride<>>;
/// Any strided 2-D view (a transposed or sliced array), copied when read.
template <class S>
using strided_map = Eigen::Map<const matrix<S>, Eigen::Unaligned, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

/// One (rows, cols) real matrix inside a Python array (float64 or float32), not owning its memory.
struct real_view {
  const void* data = nullptr;
  bool is_float32 = false;
  index rows = 0, cols = 0;
  index row_stride = 0, col_stride = 0;  ///< in elements

  /// Calls `fn` with the values as S (see visit).
  template <class S, class F>
  decltype(auto) visit_as(F& fn) const {
    const auto* p = static_cast<const S*>(data);
    const index outer = rows <= 1 ? cols : row_stride;
    if ((col_stride == 1 || cols <= 1) && outer >= cols) return fn(rows_map<S>(p, rows, cols, Eigen::OuterStride<>(outer)));
    const matrix<S> copy = strided_map<S>(p, rows, cols, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(row_stride, col_stride));
    return fn(copy);
  }

  /// Calls `fn` with the values in their own precision: a rows_map<S> (no copy) when rows are contiguous, else an
  /// owning matrix<S> copy.
  template <class F>
  decltype(auto) visit(F&& fn) const {
    if (is_float32) return visit_as<float>(fn);
    return visit_as<double>(fn);
  }
  /// An owning float64 copy (float32 values widened exactly).
  [[nodiscard]] matrix_d to_matrix() const {
    return visit([](const auto& m) -> matrix_d { return m.template cast<double>(); });
  }
};

/// Python exception types, one per acttok error class (created when the module is imported).
struct exception_types {
  PyObject* error = nullptr;
  PyObject* invalid_input = nullptr;
  PyObject* decode_error = nullptr;
  PyObject* format_error = nullptr;
};
exception_types& exceptions();

/// `obj` as a CPU array: arrays and DLPack producers as they are; objects with `.numpy()` (torch tensors, detached
/// first when they have `.detach()`) through it; lists and tuples through numpy.asarray.
/// @throws invalid_input naming `where` when none of these gives an array
[[nodiscard]] any_array as_array(nb::handle obj, std::string_view where);

/// The real array `a` of `ndim` dimensions. @throws invalid_input naming `where`, the dtype or the shape found and
/// the one expected (float32 or float64; ndim)
void check_real(const any_array& a, std::size_t ndim, std::string_view where);

/// The 2-D real matrix `a` (checked by check_real), or its `i`-th (H, D) slice of a 3-D array.
[[nodiscard]] real_view view_2d(const any_array& a);
[[nodiscard]] real_view view_slice(const any_array& a, std::size_t i);

/// Real matrices from a (B, H, D) array or a list of (H, D) arrays; `owners` keeps the arrays alive.
/// @throws invalid_input naming `where` and the element for anything else
[[nodiscard]] std::vector<real_view> views_of_batch(nb::handle obj, std::string_view where, std::vector<any_array>& owners);

/// An owning float64 matrix of one (N, D) array (an episode or a chunk).
/// @throws invalid_input naming `where`, the dtype or the shape found and the one expected (check_real)
[[nodiscard]] matrix_d matrix_of(nb::handle obj, std::string_view where);

/// Owning float64 matrices from a list of (N_i, D) arrays (a dataset of episodes), or from one (N, D) array.
[[nodiscard]] std::vector<matrix_d> matrices_of_list(nb::handle obj, std::string_view where);

/// A NumPy array that owns `m` (moved, no copy).
[[nodiscard]] nb::object to_numpy(matrix_d&& m);
/// A NumPy (B, H, D) float64 array of equally shaped matrices (one copy into the new buffer, GIL released).
[[nodiscard]] nb::object stack_to_numpy(const std::vector<matrix_d>& ms);
/// A 1-D NumPy array that owns `v`.
template <class T>
[[nodiscard]] nb::object vector_to_numpy(std::vector<T>&& v) {
  auto* owned = new std::vector<T>(std::move(v));
  nb::capsule del(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::cast(nb::ndarray<nb::numpy, T, nb::ndim<1>>(owned->data(), {owned->size()}, del));
}

}  // namespace acttok::python
