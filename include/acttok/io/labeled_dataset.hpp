// SPDX-License-Identifier: Apache-2.0
// acttok: a dataset of episodes together with its name and column labels, as the readers return it.
#pragma once

#include <filesystem>
#include <fstream>
#include <ios>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

namespace acttok {

/// Episodes read from a file (or generated), with a name for reports and one label per action dimension.
///
/// - `name`: a short name for tables and plots (e.g. "pusht" for `.../pusht/actions.csv`, "synthetic-7d").
/// - `episodes`: N_i×D matrices, rows are timesteps; every episode has the same D = `columns.size()`.
/// - `columns`: the action dimensions' labels (the CSV header after `episode,t`; "a0".."a{D-1}" for NumPy and HDF5).
struct labeled_dataset {
  std::string name;
  acttok::dataset<double> episodes;
  std::vector<std::string> columns;

  /// D, the number of action dimensions.
  [[nodiscard]] index dims() const noexcept { return static_cast<index>(columns.size()); }
  /// Total count of timesteps over all episodes.
  [[nodiscard]] index steps() const noexcept {
    index total = 0;
    for (const auto& e : episodes) total += e.rows();
    return total;
  }
};

namespace detail {

/// The name a reader gives a dataset file: the parent folder for `.../<set>/actions.<ext>` (the layout of the shared
/// data), else the file's stem.
template <class = void>
[[nodiscard]] inline std::string dataset_name_for(const std::filesystem::path& file) {
  if (file.stem() == "actions") {
    const auto parent = file.parent_path().filename();
    if (!parent.empty() && parent != "." && parent != "..") return parent.string();
  }
  return file.stem().string();
}

/// Reads a whole file into memory. Missing files, directories and unreadable files are format_errors naming the
/// file, prefixed with `where` (the public function's name).
template <class = void>
[[nodiscard]] inline std::string read_file_bytes(const std::filesystem::path& file, std::string_view where) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) raise<format_error>(where, ": ", file.string(), ": no such file");
  if (std::filesystem::is_directory(status))
    raise<format_error>(where, ": ", file.string(), ": is a directory, expected a file");
  std::ifstream in(file, std::ios::binary);
  if (!in) raise<format_error>(where, ": ", file.string(), ": cannot be opened for reading");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(in.tellg());
  if (size < 0) raise<format_error>(where, ": ", file.string(), ": cannot determine the file size");
  in.seekg(0, std::ios::beg);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size))
    raise<format_error>(where, ": ", file.string(), ": read failed after ", in.gcount(), " of ", size, " bytes");
  return bytes;
}

/// Labels "a0".."a{dims-1}" for formats that store no column names.
template <class = void>
[[nodiscard]] inline std::vector<std::string> default_columns(index dims) {
  std::vector<std::string> columns;
  columns.reserve(static_cast<std::size_t>(dims));
  for (index d = 0; d < dims; ++d) {
    std::string name(1, 'a');  // built by appending: GCC 12 warns falsely (-Wrestrict) on "a" + std::string
    name += std::to_string(d);
    columns.push_back(std::move(name));
  }
  return columns;
}

}  // namespace detail
}  // namespace acttok
