// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: reading Python arrays and writing NumPy arrays (see arrays.hpp).
#include "arrays.hpp"

#include <cstring>
#include <string>

namespace acttok::python {

exception_types& exceptions() {
  static exception_types types;
  return types;
}

namespace {

std::string python_type_name(nb::handle obj) { return nb::type_name(obj.type()).c_str(); }

std::string dtype_name(const nb::dlpack::dtype& t) {
  const char* kind = "unknown";
  switch (static_cast<nb::dlpack::dtype_code>(t.code)) {
    case nb::dlpack::dtype_code::Int: kind = "int"; break;
    case nb::dlpack::dtype_code::UInt: kind = "uint"; break;
    case nb::dlpack::dtype_code::Float: kind = "float"; break;
    case nb::dlpack::dtype_code::Complex: kind = "complex"; break;
    case nb::dlpack::dtype_code::Bool: return "bool";
    default: break;
  }
  return kind + std::to_string(t.bits);
}

std::string shape_of(const any_array& a) {
  std::string s = "(";
  for (std::size_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

bool is_sequence(nb::handle obj) { return PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr()); }

}  // namespace

any_array as_array(nb::handle obj, std::string_view where) {
  any_array a;
  if (nb::try_cast(obj, a, false)) return a;
  nb::object o = nb::borrow(obj);
  try {
    if (nb::hasattr(o, "numpy")) {  // torch tensors (and the like) without importing torch
      if (nb::hasattr(o, "detach")) o = o.attr("detach")();
      if (nb::hasattr(o, "cpu")) o = o.attr("cpu")();
      o = o.attr("numpy")();
    } else if (is_sequence(o)) {
      o = nb::module_::import_("numpy").attr("asarray")(o);
    }
  } catch (const nb::python_error& e) {
    detail::raise<invalid_input>(where, ": cannot read a ", python_type_name(obj), " as an array: ", e.what());
  }
  if (nb::try_cast(o, a, false)) return a;
  detail::raise<invalid_input>(where, ": expected a NumPy array of float32 or float64 values, got a ", python_type_name(obj));
}

void check_real(const any_array& a, std::size_t ndim, std::string_view where) {
  if (a.dtype() != nb::dtype<double>() && a.dtype() != nb::dtype<float>())
    detail::raise<invalid_input>(where, ": the array's dtype is ", dtype_name(a.dtype()),
                                 ", expected float64 or float32 (convert with .astype(numpy.float64))");
  if (a.ndim() != ndim)
    detail::raise<invalid_input>(where, ": the array has shape ", shape_of(a), " (", a.ndim(), "-D), expected a ",
                                 ndim, "-D array", ndim == 2 ? " (H, D): rows are timesteps, columns action dimensions"
                                                             : " (B, H, D) or a list of (H, D) arrays");
}

real_view view_2d(const any_array& a) {
  return {a.data(), a.dtype() == nb::dtype<float>(), static_cast<index>(a.shape(0)), static_cast<index>(a.shape(1)),
          static_cast<index>(a.stride(0)), static_cast<index>(a.stride(1))};
}

real_view view_slice(const any_array& a, std::size_t i) {
  const std::size_t item = a.dtype().bits / 8;
  const auto* base = static_cast<const char*>(a.data()) + static_cast<std::ptrdiff_t>(i) * a.stride(0) *
                                                               static_cast<std::ptrdiff_t>(item);
  return {base, a.dtype() == nb::dtype<float>(), static_cast<index>(a.shape(1)), static_cast<index>(a.shape(2)),
          static_cast<index>(a.stride(1)), static_cast<index>(a.stride(2))};
}

std::vector<real_view> views_of_batch(nb::handle obj, std::string_view where, std::vector<any_array>& owners) {
  std::vector<real_view> views;
  if (is_sequence(obj)) {
    const auto n = static_cast<std::size_t>(nb::len(obj));
    views.reserve(n);
    owners.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::string at = std::string(where) + ": chunk " + std::to_string(i);
      owners.push_back(as_array(obj[i], at));
      check_real(owners.back(), 2, at);
      views.push_back(view_2d(owners.back()));
    }
    return views;
  }
  owners.push_back(as_array(obj, where));
  check_real(owners.back(), 3, where);
  const any_array& a = owners.back();
  views.reserve(a.shape(0));
  for (std::size_t i = 0; i < a.shape(0); ++i) views.push_back(view_slice(a, i));
  return views;
}

matrix_d matrix_of(nb::handle obj, std::string_view where) {
  const any_array a = as_array(obj, where);
  check_real(a, 2, where);
  return view_2d(a).to_matrix();
}

std::vector<matrix_d> matrices_of_list(nb::handle obj, std::string_view where) {
  std::vector<any_array> owners;
  std::vector<real_view> views;
  if (!is_sequence(obj)) {
    any_array a = as_array(obj, where);
    if (a.ndim() == 2) {  // one episode
      check_real(a, 2, where);
      owners.push_back(a);
      views.push_back(view_2d(a));
    }
  }
  if (views.empty()) views = views_of_batch(obj, where, owners);
  std::vector<matrix_d> out;
  out.reserve(views.size());
  for (const auto& v : views) out.push_back(v.to_matrix());
  return out;
}

nb::object to_numpy(matrix_d&& m) {
  auto* owned = new matrix_d(std::move(m));
  nb::capsule del(owned, [](void* p) noexcept { delete static_cast<matrix_d*>(p); });
  const std::size_t shape[2] = {static_cast<std::size_t>(owned->rows()), static_cast<std::size_t>(owned->cols())};
  return nb::cast(nb::ndarray<nb::numpy, double, nb::ndim<2>>(owned->data(), 2, shape, del));
}

nb::object stack_to_numpy(const std::vector<matrix_d>& ms) {
  const std::size_t b = ms.size();
  const std::size_t h = b > 0 ? static_cast<std::size_t>(ms[0].rows()) : 0;
  const std::size_t d = b > 0 ? static_cast<std::size_t>(ms[0].cols()) : 0;
  auto* owned = new std::vector<double>(b * h * d);
  {
    nb::gil_scoped_release nogil;
    for (std::size_t i = 0; i < b; ++i)
      if (h * d > 0) std::memcpy(owned->data() + i * h * d, ms[i].data(), h * d * sizeof(double));
  }
  nb::capsule del(owned, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
  const std::size_t shape[3] = {b, h, d};
  return nb::cast(nb::ndarray<nb::numpy, double, nb::ndim<3>>(owned->data(), 3, shape, del));
}

}  // namespace acttok::python
