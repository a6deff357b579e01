// SPDX-License-Identifier: Apache-2.0
// acttok: read a dataset file of any supported format, chosen by its extension.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/io/csv.hpp"
#include "acttok/io/labeled_dataset.hpp"
#include "acttok/io/npy.hpp"
#ifdef ACTTOK_WITH_HDF5
#include "acttok/io/hdf5.hpp"
#endif

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace acttok {

/// True when this build can read HDF5 files (ACTTOK_WITH_HDF5 was defined before including this header).
#ifdef ACTTOK_WITH_HDF5
inline constexpr bool reader_has_hdf5 = true;
#else
inline constexpr bool reader_has_hdf5 = false;
#endif

/// Reads a dataset file, choosing the reader by its extension (case-insensitive): `.csv` → read_csv, `.npy` →
/// read_npy, `.npz` → read_npz, `.h5` / `.hdf5` → read_hdf5 (only when ACTTOK_WITH_HDF5 is defined and the program
/// links the HDF5 C library; see acttok/io/hdf5.hpp).
/// @throws format_error  for an unknown extension (listing the known ones), for HDF5 files in a build without
///                       ACTTOK_WITH_HDF5 (saying how to enable it), and whatever the chosen reader throws
template <class = void>
[[nodiscard]] inline labeled_dataset read_dataset(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
  if (ext == ".csv") return read_csv(file);
  if (ext == ".npy") return read_npy(file);
  if (ext == ".npz") return read_npz(file);
  if (ext == ".h5" || ext == ".hdf5") {
#ifdef ACTTOK_WITH_HDF5
    return read_hdf5(file);
#else
    detail::raise<format_error>("acttok::read_dataset: ", file.string(),
                                ": HDF5 support is not compiled in; define ACTTOK_WITH_HDF5 and link the HDF5 C "
                                "library (find_package(HDF5 COMPONENTS C), HDF5::HDF5), or convert the file to .npz");
#endif
  }
  detail::raise<format_error>("acttok::read_dataset: ", file.string(), ": unknown extension '", ext,
                              "', expected .csv, .npy, .npz, .h5 or .hdf5");
}

}  // namespace acttok
