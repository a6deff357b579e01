// SPDX-License-Identifier: Apache-2.0
// acttok: read a dataset file of any supported format, chosen by its extension.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/limits.hpp"
#include "acttok/io/csv.hpp"
#include "acttok/io/labeled_dataset.hpp"
#include "acttok/io/npy.hpp"
#ifdef ACTTOK_WITH_HDF5
#include "acttok/io/hdf5.hpp"
#endif

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <new>
#include <string>

namespace acttok {

/// True when this build can read HDF5 files (ACTTOK_WITH_HDF5 was defined before including this header).
#ifdef ACTTOK_WITH_HDF5
inline constexpr bool reader_has_hdf5 = true;
#else
inline constexpr bool reader_has_hdf5 = false;
#endif

namespace detail {

/// read_dataset's dispatch by extension, once the file's size is within the limit.
template <class = void>
[[nodiscard]] inline labeled_dataset read_dataset_by_extension(const std::filesystem::path& file, const limits& lim,
                                                              unsigned threads) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
  if (ext == ".csv") return read_csv(file, lim, threads);
  if (ext == ".npy") return read_npy(file);
  if (ext == ".npz") return read_npz(file);
  if (ext == ".h5" || ext == ".hdf5") {
#ifdef ACTTOK_WITH_HDF5
    return read_hdf5(file);
#else
    raise<format_error>("acttok::read_dataset: ", file.string(),
                        ": HDF5 support is not compiled in; define ACTTOK_WITH_HDF5 and link the HDF5 C "
                        "library (find_package(HDF5 COMPONENTS C), HDF5::HDF5), or convert the file to .npz");
#endif
  }
  raise<format_error>("acttok::read_dataset: ", file.string(), ": unknown extension '", ext,
                      "', expected .csv, .npy, .npz, .h5 or .hdf5");
}

}  // namespace detail

/// Reads a dataset file, choosing the reader by its extension (case-insensitive): `.csv` → read_csv, `.npy` →
/// read_npy, `.npz` → read_npz, `.h5` / `.hdf5` → read_hdf5 (only when ACTTOK_WITH_HDF5 is defined and the program
/// links the HDF5 C library; see acttok/io/hdf5.hpp). A regular file larger than lim.file_bytes is refused before
/// it is read; running out of memory while reading is a format_error naming the file. `threads` bounds the workers
/// of the readers that parse in parallel (CSV; 0: all hardware threads).
/// @throws format_error  for an unknown extension (listing the known ones), for HDF5 files in a build without
///                       ACTTOK_WITH_HDF5 (saying how to enable it), and whatever the chosen reader throws
template <class = void>
[[nodiscard]] inline labeled_dataset read_dataset(const std::filesystem::path& file, const limits& lim = {},
                                                  unsigned threads = 0) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) {
    const std::uintmax_t size = std::filesystem::file_size(file, ec);
    if (!ec && size > lim.file_bytes)
      detail::raise<format_error>("acttok::read_dataset: ", file.string(), ": has ", size,
                                  " bytes, more than the limit of ", lim.file_bytes, " (acttok::limits::file_bytes)");
  }
  try {
    return detail::read_dataset_by_extension(file, lim, threads);
  } catch (const std::bad_alloc&) {
    detail::raise<format_error>("acttok::read_dataset: ", file.string(), ": out of memory reading the file");
  }
}

}  // namespace acttok
