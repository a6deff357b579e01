// SPDX-License-Identifier: Apache-2.0
// acttok: read robomimic/LIBERO HDF5 demonstration files (data/demo_*/actions) through the HDF5 C library.
//
// This is the only acttok header that needs a library besides Eigen and nlohmann_json: a program that includes it
// must link the HDF5 C library (CMake: `find_package(HDF5 REQUIRED COMPONENTS C)` and
// `target_link_libraries(app PRIVATE HDF5::HDF5)`, or `hdf5::hdf5` with HDF5's own config). Programs that do not
// include it never need HDF5. `acttok/io/reader.hpp` includes it only when ACTTOK_WITH_HDF5 is defined.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/detail/isolated_read.hpp"
#include "acttok/io/labeled_dataset.hpp"

#include <chrono>

namespace acttok {
namespace detail {

/// HDF5's H5P_DEFAULT, H5S_ALL and H5E_DEFAULT are the C macro `(hid_t)0`, an old-style cast that -Wold-style-cast
/// reports when the HDF5 headers are not on a system include path; named constants keep the casts out of user code.
inline constexpr hid_t h5_default = 0;  // H5P_DEFAULT, H5E_DEFAULT
inline constexpr hid_t h5_all = 0;      // H5S_ALL
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#endif
static_assert(H5P_DEFAULT == h5_default && H5E_DEFAULT == h5_default && H5S_ALL == h5_all,
              "this HDF5 version changed its default identifiers; update acttok/io/hdf5.hpp");
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

/// Owns an HDF5 identifier and closes it with `close` (H5Fclose, H5Gclose, ...) when it goes out of scope.
class h5_handle {
 public:
  using closer = herr_t (*)(hid_t);
  h5_handle(hid_t id, closer close) noexcept : id_(id), close_(close) {}
  h5_handle(const h5_handle&) = delete;
  h5_handle& operator=(const h5_handle&) = delete;
  ~h5_handle() {
    if (id_ >= 0) close_(id_);
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }

 private:
  hid_t id_;
  closer close_;
};

/// Silences HDF5's automatic error-stack printing while acttok probes a file (we report errors ourselves), and
/// restores the caller's handler afterwards: the handler is process-wide state that is not ours to keep.
class h5_quiet {
 public:
  h5_quiet() noexcept {
    H5Eget_auto2(h5_default, &func_, &data_);
    H5Eset_auto2(h5_default, nullptr, nullptr);
  }
  h5_quiet(const h5_quiet&) = delete;
  h5_quiet& operator=(const h5_quiet&) = delete;
  ~h5_quiet() { H5Eset_auto2(h5_default, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

}  // namespace detail

/// read_hdf5 without the child process: libhdf5 parses the file inside the calling process.
/// Same contract as read_hdf5, except that a damaged or crafted file can crash the caller inside libhdf5 (fuzzing
/// found a NULL memcpy and a huge metadata allocation in Debian's 1.10.8). Only for trusted files, where the fork
/// costs too much or is not available.
[[nodiscard]] inline labeled_dataset read_hdf5_in_process(const std::filesystem::path& file) {
  constexpr std::string_view where = "acttok::read_hdf5";
  const std::string fname = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) detail::raise<format_error>(where, ": ", fname, ": no such file");
  const detail::h5_quiet quiet;
  if (H5Fis_hdf5(fname.c_str()) <= 0)
    detail::raise<format_error>(where, ": ", fname, ": not an HDF5 file (no HDF5 signature)");
  const detail::h5_handle f(H5Fopen(fname.c_str(), H5F_ACC_RDONLY, detail::h5_default), H5Fclose);
  if (!f.valid()) detail::raise<format_error>(where, ": ", fname, ": HDF5 cannot open the file");

  if (H5Lexists(f.get(), "data", detail::h5_default) <= 0)
    detail::raise<format_error>(where, ": ", fname, ": group '/data' is missing (expected the robomimic/LIBERO ",
                                "layout /data/demo_<k>/actions)");
  const detail::h5_handle data(H5Gopen2(f.get(), "data", detail::h5_default), H5Gclose);
  if (!data.valid()) detail::raise<format_error>(where, ": ", fname, ": '/data' exists but is not a group");

  // Collect demo_<k> names with their numbers.
  H5G_info_t info{};
  if (H5Gget_info(data.get(), &info) < 0)
    detail::raise<format_error>(where, ": ", fname, ": cannot list the members of '/data'");
  std::vector<std::pair<std::uint64_t, std::string>> demos;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(data.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, detail::h5_default);
    if (len < 0) detail::raise<format_error>(where, ": ", fname, ": cannot read the name of member ", i, " of '/data'");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(data.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), detail::h5_default);
    name.resize(static_cast<std::size_t>(len));
    constexpr std::string_view prefix = "demo_";
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    std::uint64_t k = 0;
    const char* first = name.data() + prefix.size();
    const char* last = name.data() + name.size();
    const auto r = std::from_chars(first, last, k);
    if (first == last || r.ec != std::errc{} || r.ptr != last)
      detail::raise<format_error>(where, ": ", fname, ": '/data/", name,
                                  "' has no numeric suffix (expected demo_<k> with k = 0, 1, 2, ...)");
    demos.emplace_back(k, std::move(name));
  }
  if (demos.empty())
    detail::raise<format_error>(where, ": ", fname, ": '/data' holds no demo_<k> groups (", info.nlinks,
                                " other members)");
  std::sort(demos.begin(), demos.end());

  labeled_dataset out;
  out.name = file.stem().string();
  out.episodes.reserve(demos.size());
  index dims = 0;
  std::string first_path;
  for (const auto& [k, name] : demos) {
    const std::string rel = name + "/actions";
    const std::string path = "/data/" + rel;
    if (H5Lexists(data.get(), name.c_str(), detail::h5_default) <= 0 ||
        H5Lexists(data.get(), rel.c_str(), detail::h5_default) <= 0)
      detail::raise<format_error>(where, ": ", fname, ": dataset '", path, "' is missing");
    const detail::h5_handle ds(H5Dopen2(data.get(), rel.c_str(), detail::h5_default), H5Dclose);
    if (!ds.valid()) detail::raise<format_error>(where, ": ", fname, ": '", path, "' is not a dataset");
    const detail::h5_handle space(H5Dget_space(ds.get()), H5Sclose);
    const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 0) detail::raise<format_error>(where, ": ", fname, ": cannot read the shape of '", path, "'");
    std::vector<hsize_t> shape(static_cast<std::size_t>(rank));
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), shape.data(), nullptr);
    std::string shape_text = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) shape_text += (i > 0 ? ", " : "") + std::to_string(shape[i]);
    shape_text += shape.size() == 1 ? ",)" : ")";
    if (rank != 2 || shape[0] == 0 || shape[1] == 0)
      detail::raise<format_error>(where, ": ", fname, ": '", path, "' has shape ", shape_text,
                                  ", expected (N, D) with N, D >= 1");
    const detail::h5_handle type(H5Dget_type(ds.get()), H5Tclose);
    const H5T_class_t cls = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
    const std::size_t size = type.valid() ? H5Tget_size(type.get()) : 0;
    if (cls != H5T_FLOAT || (size != 4 && size != 8))
      detail::raise<format_error>(where, ": ", fname, ": '", path, "' with shape ", shape_text, " has a ", size,
                                  "-byte ",
                                  cls == H5T_INTEGER ? "integer"
                                  : cls == H5T_FLOAT ? "float"
                                                     : "non-numeric",
                                  " type, expected float32 or float64");
    // A damaged header can declare any shape; bound it by what the file can hold before allocating. Unfiltered data
    // is stored as is; compressed (filtered) chunks expand at most ~1032:1 (DEFLATE's limit).
    const detail::h5_handle plist(H5Dget_create_plist(ds.get()), H5Pclose);
    const int filters = plist.valid() ? H5Pget_nfilters(plist.get()) : 0;
    const std::uintmax_t file_bytes = std::filesystem::file_size(file, ec);
    const std::uintmax_t capacity = ec ? 0 : (filters > 0 ? file_bytes * 1032 : file_bytes);
    if (shape[0] > capacity / shape[1] / size)
      detail::raise<format_error>(where, ": ", fname, ": '", path, "' declares shape ", shape_text, " of ", size,
                                  "-byte values, more than the ", file_bytes, "-byte file can hold",
                                  filters > 0 ? " even compressed" : "");
    const auto n = static_cast<index>(shape[0]);
    const auto d = static_cast<index>(shape[1]);
    if (dims != 0 && d != dims)
      detail::raise<format_error>(where, ": ", fname, ": '", path, "' has shape ", shape_text, ", D = ", d,
                                  " action dimensions, but '", first_path, "' has D = ", dims);
    if (dims == 0) first_path = path;
    dims = d;
    matrix_d episode(n, d);
    // HDF5 converts float32 to double while reading (exactly: every float is a double).
    if (H5Dread(ds.get(), H5T_NATIVE_DOUBLE, detail::h5_all, detail::h5_all, detail::h5_default, episode.data()) < 0)
      detail::raise<format_error>(where, ": ", fname, ": reading '", path, "' failed (damaged file?)");
    for (index t = 0; t < n; ++t)
      for (index j = 0; j < d; ++j)
        if (!std::isfinite(episode(t, j)))
          detail::raise<format_error>(where, ": ", fname, ": '", path, "' has ", episode(t, j), " at [", t, ", ", j,
                                      "]; actions must be finite");
    out.episodes.push_back(std::move(episode));
  }
  out.columns = detail::default_columns(dims);
  return out;
}

/// How read_hdf5 contains the HDF5 library.
struct hdf5_read_options {
  /// child_process: parse in a forked child, so a crash inside libhdf5 becomes a format_error (POSIX; elsewhere
  /// read_hdf5 reads in process). in_process: read_hdf5_in_process, for trusted files.
  enum class isolation { child_process, in_process } mode = isolation::child_process;
  /// The child is killed and the read refused after this long (a damaged file can make libhdf5 loop).
  std::chrono::milliseconds timeout = std::chrono::minutes(10);
};

/// Reads the actions of an HDF5 file in the robomimic / LIBERO layout: groups `/data/demo_<k>` each holding a
/// dataset `actions` of shape [N, D], float32 or float64. Demos are returned sorted by the number k (demo_2 before
/// demo_10, unlike HDF5's name order); members of `/data` not named `demo_*` are ignored (robomimic keeps only
/// demos there; masks live in `/mask`).
/// @param file  the .hdf5/.h5 file; the dataset's name is its stem
/// @returns     one episode per demo, as double; columns "a0".."a{D-1}"
/// @throws format_error  naming the file and the dataset path: not an HDF5 file, missing `/data` group or
///                       `/data/demo_k/actions` dataset, `demo_` with a non-numeric suffix, no demos, rank other
///                       than 2, empty arrays, a non-float dtype, D differing between demos, NaN/Inf values
/// @note Needs the HDF5 C library at link time (see the top of this header).
/// @throws format_error  also when libhdf5 crashes on the file (the message names the file and the signal) or does
///                       not finish within options.timeout
/// The file format itself is parsed by libhdf5, which is not hardened against hostile files (fuzzing found a NULL
/// memcpy and a huge metadata allocation in Debian's 1.10.8). So by default the file is parsed in a forked child
/// that sends the arrays back over a pipe: a crash there kills only the child. acttok checks everything it is
/// handed (layout, rank, dtype, a shape bounded by the file's size, finite values) in the child as well.
/// @see robomimic "Dataset Structure" (robomimic.github.io/docs/datasets/overview.html)
[[nodiscard]] inline labeled_dataset read_hdf5(const std::filesystem::path& file,
                                               const hdf5_read_options& options = {}) {
#ifdef ACTTOK_HAS_FORK
  if (options.mode == hdf5_read_options::isolation::child_process)
    return detail::read_in_child("acttok::read_hdf5", file.string(), "HDF5", options.timeout,
                                 [&file] { return read_hdf5_in_process(file); });
#endif
  return read_hdf5_in_process(file);
}

}  // namespace acttok
