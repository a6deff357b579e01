// SPDX-License-Identifier: Apache-2.0
// acttok: read NumPy .npy arrays and uncompressed .npz archives of action episodes.
#pragma once

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/labeled_dataset.hpp"

namespace acttok {
namespace detail {

/// A decoded .npy array: its shape and its values converted to double in C (row-major) order.
struct npy_array {
  std::vector<std::int64_t> shape;
  std::string descr;  // the dtype as written, e.g. "<f4", for messages
  std::vector<double> values;
};

/// Formats a shape like NumPy does: (3,), (2, 5).
template <class = void>
[[nodiscard]] inline std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ',';
  return s + ")";
}

/// Little-endian unsigned read of `n` bytes at `p` (zip and .npy header fields are little-endian).
template <class = void>
[[nodiscard]] inline std::uint64_t read_le(const char* p, int n) noexcept {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

namespace lazy {
/// Parser for the Python dict literal in a .npy header: {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }.
template <class = void>
class npy_header_parser {
 public:
  npy_header_parser(std::string_view text, std::string_view where, const std::string& what)
      : s_(text), where_(where), what_(what) {}

  void parse(std::string& descr, bool& fortran_order, std::vector<std::int64_t>& shape) {
    bool have_descr = false;
    bool have_order = false;
    bool have_shape = false;
    skip_ws();
    expect('{');
    while (true) {
      skip_ws();
      if (peek() == '}') break;
      const std::string key = string_literal();
      skip_ws();
      expect(':');
      skip_ws();
      if (key == "descr") {
        if (peek() == '[') fail("structured (record) dtypes are not supported; save a plain float or integer array");
        descr = string_literal();
        have_descr = true;
      } else if (key == "fortran_order") {
        if (s_.substr(i_, 4) == "True") {
          fortran_order = true;
          i_ += 4;
        } else if (s_.substr(i_, 5) == "False") {
          fortran_order = false;
          i_ += 5;
        } else {
          fail("'fortran_order' is neither True nor False");
        }
        have_order = true;
      } else if (key == "shape") {
        shape = tuple();
        have_shape = true;
      } else {
        fail("unexpected header key '" + key + "'");
      }
      skip_ws();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      skip_ws();
      if (peek() != '}') fail("expected ',' or '}' in the header dictionary");
    }
    if (!have_descr || !have_order || !have_shape)
      fail("the header dictionary lacks one of 'descr', 'fortran_order', 'shape'");
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    // The header is padded with spaces and ends in '\n'; trim it so the message stays on one line.
    std::string_view shown = s_;
    while (!shown.empty() && (shown.back() == ' ' || shown.back() == '\n' || shown.back() == '\r'))
      shown.remove_suffix(1);
    raise<format_error>(where_, ": ", what_, ": bad .npy header (", why, "): ", shown);
  }
  [[nodiscard]] char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  std::string string_literal() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a quoted string");
    const std::size_t close = s_.find(quote, i_ + 1);
    if (close == std::string_view::npos) fail("unterminated string");
    std::string out(s_.substr(i_ + 1, close - i_ - 1));
    i_ = close + 1;
    return out;
  }
  std::vector<std::int64_t> tuple() {
    std::vector<std::int64_t> out;
    expect('(');
    while (true) {
      skip_ws();
      if (peek() == ')') {
        ++i_;
        return out;
      }
      std::int64_t v = 0;
      const auto r = std::from_chars(s_.data() + i_, s_.data() + s_.size(), v);
      if (r.ec != std::errc{} || v < 0) fail("the shape is not a tuple of non-negative integers");
      i_ = static_cast<std::size_t>(r.ptr - s_.data());
      out.push_back(v);
      skip_ws();
      if (peek() == ',')
        ++i_;
      else if (peek() != ')')
        fail("expected ',' or ')' in the shape");
    }
  }

  std::string_view s_;
  std::string_view where_;
  const std::string& what_;
  std::size_t i_ = 0;
};
}  // namespace lazy
using npy_header_parser = lazy::npy_header_parser<>;

/// Reads one element of type T stored at `p`, byte-swapping when the file's byte order is not the host's.
template <class T>
[[nodiscard]] inline T load_element(const char* p, bool swap) noexcept {
  using bits_t =
      std::conditional_t<sizeof(T) == 1, std::uint8_t,
                         std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                            std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  bits_t bits{};
  std::memcpy(&bits, p, sizeof(T));
  if (swap) {
    // Reverse the bytes in 64-bit arithmetic (no promotions of narrow types to int).
    std::uint64_t wide = bits;
    std::uint64_t swapped = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      swapped = (swapped << 8) | (wide & 0xFFU);
      wide >>= 8;
    }
    bits = static_cast<bits_t>(swapped);
  }
  return std::bit_cast<T>(bits);
}

/// Decodes a whole .npy file held in `bytes`. `what` names it in messages ("f.npy" or "f.npz: array 'x'").
/// Supports format versions 1.0, 2.0 and 3.0, dtypes <f8 <f4 and integer <i1..<i8 <u1..<u8 (and their big-endian
/// '>' forms), C or Fortran order. Integers beyond ±2^53 are refused (double cannot hold them exactly) and float
/// NaN/Inf are refused.
template <class = void>
[[nodiscard]] inline npy_array parse_npy(std::string_view bytes, std::string_view where, const std::string& what) {
  constexpr std::string_view magic = "\x93NUMPY";
  if (bytes.size() < 10 || bytes.substr(0, 6) != magic)
    raise<format_error>(where, ": ", what, ": not a .npy file (missing the \\x93NUMPY magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  const auto minor = static_cast<unsigned char>(bytes[7]);
  std::size_t header_len = 0;
  std::size_t header_start = 0;
  if (major == 1) {
    header_len = static_cast<std::size_t>(read_le(bytes.data() + 8, 2));
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) raise<format_error>(where, ": ", what, ": truncated .npy header");
    header_len = static_cast<std::size_t>(read_le(bytes.data() + 8, 4));
    header_start = 12;
  } else {
    raise<format_error>(where, ": ", what, ": .npy format version ", int{major}, ".", int{minor},
                        " is not supported (expected 1.0, 2.0 or 3.0)");
  }
  if (header_len > bytes.size() - header_start)
    raise<format_error>(where, ": ", what, ": truncated .npy header (", header_len, " bytes announced, ",
                        bytes.size() - header_start, " present)");
  const std::string_view header = bytes.substr(header_start, header_len);

  npy_array out;
  bool fortran_order = false;
  npy_header_parser(header, where, what).parse(out.descr, fortran_order, out.shape);

  // dtype: byte order, kind, item size.
  const std::string& descr = out.descr;
  const bool descr_ok = descr.size() >= 3 && (descr[0] == '<' || descr[0] == '>' || descr[0] == '|' || descr[0] == '=');
  const char kind = descr_ok ? descr[1] : '?';
  int item = 0;
  if (descr_ok) {
    const auto r = std::from_chars(descr.data() + 2, descr.data() + descr.size(), item);
    if (r.ec != std::errc{} || r.ptr != descr.data() + descr.size()) item = 0;
  }
  const bool supported =
      descr_ok && ((kind == 'f' && (item == 4 || item == 8)) ||
                   ((kind == 'i' || kind == 'u') && (item == 1 || item == 2 || item == 4 || item == 8)));
  if (!supported)
    raise<format_error>(where, ": ", what, ": dtype '", descr, "' with shape ", shape_text(out.shape),
                        " is not supported (expected float64 '<f8', float32 '<f4' or an integer type)");
  const bool little = descr[0] == '<' || (descr[0] != '>' && std::endian::native == std::endian::little);
  const bool swap = little != (std::endian::native == std::endian::little);

  // Element count with overflow checks: a damaged header must not make us allocate absurd amounts.
  const std::size_t payload = bytes.size() - header_start - header_len;
  std::size_t count = 1;
  for (const auto dim : out.shape) {
    const auto d = static_cast<std::size_t>(dim);
    if (d != 0 && count > payload / d + 1)
      raise<format_error>(where, ": ", what, ": shape ", shape_text(out.shape), " does not fit the ", payload,
                          " data bytes of the file");
    count *= d;
  }
  const auto item_size = static_cast<std::size_t>(item);
  if (count > payload / item_size || count * item_size != payload)
    raise<format_error>(where, ": ", what, ": holds ", payload, " data bytes, but shape ", shape_text(out.shape),
                        " of dtype '", descr, "' needs ", count, " x ", item_size, " = ", count * item_size,
                        payload < count * item_size ? " (truncated file)" : " (trailing bytes)");

  // Destination index of source element i: identity for C order; for Fortran order the first index varies fastest.
  const std::size_t rank = out.shape.size();
  std::vector<std::size_t> c_stride(rank, 1);
  for (std::size_t k = rank; k-- > 1;) c_stride[k - 1] = c_stride[k] * static_cast<std::size_t>(out.shape[k]);
  out.values.resize(count);
  const char* src = bytes.data() + header_start + header_len;
  std::vector<std::size_t> idx(rank, 0);  // Fortran-order multi-index of the current source element
  for (std::size_t i = 0; i < count; ++i, src += item_size) {
    double v = 0.0;
    bool exact = true;
    if (kind == 'f') {
      v = item == 8 ? load_element<double>(src, swap) : static_cast<double>(load_element<float>(src, swap));
    } else if (kind == 'i') {
      std::int64_t x = 0;
      switch (item) {
        case 1:
          x = load_element<std::int8_t>(src, swap);
          break;
        case 2:
          x = load_element<std::int16_t>(src, swap);
          break;
        case 4:
          x = load_element<std::int32_t>(src, swap);
          break;
        default:
          x = load_element<std::int64_t>(src, swap);
          break;
      }
      exact = x <= (std::int64_t{1} << 53) && x >= -(std::int64_t{1} << 53);
      v = static_cast<double>(x);
    } else {
      std::uint64_t x = 0;
      switch (item) {
        case 1:
          x = load_element<std::uint8_t>(src, swap);
          break;
        case 2:
          x = load_element<std::uint16_t>(src, swap);
          break;
        case 4:
          x = load_element<std::uint32_t>(src, swap);
          break;
        default:
          x = load_element<std::uint64_t>(src, swap);
          break;
      }
      exact = x <= (std::uint64_t{1} << 53);
      v = static_cast<double>(x);
    }
    std::size_t dst = i;
    if (fortran_order && rank > 1) {
      dst = 0;
      for (std::size_t k = 0; k < rank; ++k) dst += idx[k] * c_stride[k];
      for (std::size_t k = 0; k < rank; ++k) {  // advance the Fortran multi-index (first index fastest)
        if (++idx[k] < static_cast<std::size_t>(out.shape[k])) break;
        idx[k] = 0;
      }
    }
    if (!exact)
      raise<format_error>(where, ": ", what, ": integer element ", dst, " (C order) of dtype '", descr,
                          "' exceeds 2^53 in magnitude and has no exact double");
    if (!std::isfinite(v))
      raise<format_error>(where, ": ", what, ": element ", dst, " (C order) of shape ", shape_text(out.shape), " is ",
                          std::isnan(v) ? "NaN" : "infinite", "; actions must be finite");
    out.values[dst] = v;
  }
  return out;
}

/// Appends the episodes of `a` ([N, D] is one episode, [E, N, D] is E episodes) to `out`, checking D against
/// `dims` (0 = not fixed yet).
template <class = void>
inline void append_npy_episodes(const npy_array& a, std::string_view where, const std::string& what,
                                dataset<double>& out, index& dims) {
  const auto& s = a.shape;
  const bool rank_ok = s.size() == 2 || s.size() == 3;
  bool empty = false;
  for (const auto d : s) empty = empty || d == 0;
  if (!rank_ok || empty)
    raise<format_error>(where, ": ", what, ": shape ", shape_text(s), " (dtype '", a.descr,
                        "'), expected (N, D) for one episode or (E, N, D) for E episodes, all sizes >= 1");
  const index e_count = s.size() == 3 ? static_cast<index>(s[0]) : 1;
  const auto n = static_cast<index>(s[s.size() - 2]);
  const auto d = static_cast<index>(s[s.size() - 1]);
  if (dims != 0 && d != dims)
    raise<format_error>(where, ": ", what, ": shape ", shape_text(s), " has D = ", d,
                        " action dimensions, but earlier arrays have D = ", dims);
  dims = d;
  for (index e = 0; e < e_count; ++e) out.emplace_back(Eigen::Map<const matrix_d>(a.values.data() + e * n * d, n, d));
}

/// CRC-32 (IEEE 802.3, the zip checksum), to detect damaged archive members.
template <class = void>
[[nodiscard]] inline std::uint32_t crc32(std::string_view data) noexcept {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFU;
  for (const char ch : data) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

/// One member of a zip archive: its name and its (stored, verified) bytes.
struct zip_member {
  std::string name;
  std::string_view data;
};

/// Lists the members of a zip archive held in `bytes` through its central directory (zip64 aware, as np.savez
/// writes zip64 local headers). Only STORED members are accepted; DEFLATE members get a format_error telling how to
/// save the file instead. CRCs are verified.
template <class = void>
[[nodiscard]] inline std::vector<zip_member> read_zip_stored(std::string_view bytes, std::string_view where,
                                                             const std::string& file) {
  const auto need = [&](std::uint64_t offset, std::uint64_t size, const char* what) {
    if (offset > bytes.size() || size > bytes.size() - offset)
      raise<format_error>(where, ": ", file, ": truncated or damaged zip archive (", what, " at offset ", offset,
                          " runs past the end of the ", bytes.size(), "-byte file)");
  };
  // End of central directory: 22 bytes plus a comment of up to 65535 bytes at the very end.
  if (bytes.size() < 22) raise<format_error>(where, ": ", file, ": not a zip archive (too short for .npz)");
  std::size_t eocd = std::string_view::npos;
  const std::size_t lowest = bytes.size() > 22 + 65535 ? bytes.size() - 22 - 65535 : 0;
  for (std::size_t i = bytes.size() - 22 + 1; i-- > lowest;) {
    if (read_le(bytes.data() + i, 4) == 0x06054b50U) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string_view::npos)
    raise<format_error>(where, ": ", file, ": not a zip archive (no end-of-central-directory record)");
  std::uint64_t entries = read_le(bytes.data() + eocd + 10, 2);
  std::uint64_t cd_size = read_le(bytes.data() + eocd + 12, 4);
  std::uint64_t cd_offset = read_le(bytes.data() + eocd + 16, 4);
  if ((entries == 0xFFFFU || cd_offset == 0xFFFFFFFFU || cd_size == 0xFFFFFFFFU) && eocd >= 20 &&
      read_le(bytes.data() + eocd - 20, 4) == 0x07064b50U) {
    const std::uint64_t z64 = read_le(bytes.data() + eocd - 20 + 8, 8);
    need(z64, 56, "the zip64 end-of-central-directory record");
    if (read_le(bytes.data() + z64, 4) != 0x06064b50U)
      raise<format_error>(where, ": ", file, ": damaged zip64 end-of-central-directory record");
    entries = read_le(bytes.data() + z64 + 32, 8);
    cd_size = read_le(bytes.data() + z64 + 40, 8);
    cd_offset = read_le(bytes.data() + z64 + 48, 8);
  }
  need(cd_offset, cd_size, "the central directory");

  std::vector<zip_member> members;
  std::uint64_t pos = cd_offset;
  for (std::uint64_t k = 0; k < entries; ++k) {
    need(pos, 46, "a central directory entry");
    const char* h = bytes.data() + pos;
    if (read_le(h, 4) != 0x02014b50U)
      raise<format_error>(where, ": ", file, ": damaged zip central directory (entry ", k, ")");
    const auto flags = read_le(h + 8, 2);
    const auto method = read_le(h + 10, 2);
    const auto crc = static_cast<std::uint32_t>(read_le(h + 16, 4));
    std::uint64_t csize = read_le(h + 20, 4);
    std::uint64_t usize = read_le(h + 24, 4);
    const auto name_len = read_le(h + 28, 2);
    const auto extra_len = read_le(h + 30, 2);
    const auto comment_len = read_le(h + 32, 2);
    std::uint64_t local = read_le(h + 42, 4);
    need(pos + 46, name_len + extra_len + comment_len, "a central directory entry");
    std::string name(h + 46, static_cast<std::size_t>(name_len));
    // Zip64 extended information: the 0xFFFFFFFF fields, in this order, are stored in the extra field.
    for (std::uint64_t x = 0; x + 4 <= extra_len;) {
      const char* e = h + 46 + name_len + x;
      const auto id = read_le(e, 2);
      const auto len = read_le(e + 2, 2);
      if (x + 4 + len > extra_len) break;  // a damaged extra field: stop reading it rather than run past it
      if (id == 0x0001U) {
        std::uint64_t f = 4;
        if (usize == 0xFFFFFFFFU && f + 8 <= len + 4) {
          usize = read_le(e + f, 8);
          f += 8;
        }
        if (csize == 0xFFFFFFFFU && f + 8 <= len + 4) {
          csize = read_le(e + f, 8);
          f += 8;
        }
        if (local == 0xFFFFFFFFU && f + 8 <= len + 4) local = read_le(e + f, 8);
      }
      x += 4 + len;
    }
    pos += 46 + name_len + extra_len + comment_len;

    if ((flags & 1U) != 0) raise<format_error>(where, ": ", file, ": member '", name, "' is encrypted");
    if (method == 8)
      raise<format_error>(where, ": ", file, ": member '", name,
                          "' is DEFLATE-compressed; acttok reads only uncompressed (STORED) .npz members: save the "
                          "file with np.savez, not np.savez_compressed");
    if (method != 0)
      raise<format_error>(where, ": ", file, ": member '", name, "' uses zip compression method ", method,
                          "; only STORED (0) is supported: save the file with np.savez");
    if (csize != usize)
      raise<format_error>(where, ": ", file, ": member '", name, "' is STORED but its sizes differ (", csize, " vs ",
                          usize, ")");
    need(local, 30, "a local file header");
    const char* l = bytes.data() + local;
    if (read_le(l, 4) != 0x04034b50U)
      raise<format_error>(where, ": ", file, ": member '", name, "' has a damaged local header");
    const std::uint64_t data_at = local + 30 + read_le(l + 26, 2) + read_le(l + 28, 2);
    need(data_at, usize, "member data");
    const std::string_view data = bytes.substr(static_cast<std::size_t>(data_at), static_cast<std::size_t>(usize));
    if (crc32(data) != crc)
      raise<format_error>(where, ": ", file, ": member '", name, "' fails its CRC-32 check (damaged file)");
    members.push_back({std::move(name), data});
  }
  return members;
}

/// Decodes a whole .npz archive held in `bytes` (see read_npz); `fname` names it in messages. The name is left
/// empty for the caller.
template <class = void>
[[nodiscard]] inline labeled_dataset parse_npz(std::string_view bytes, std::string_view where,
                                               const std::string& fname) {
  const auto members = read_zip_stored(bytes, where, fname);
  if (members.empty()) raise<format_error>(where, ": ", fname, ": the archive holds no arrays");
  for (const auto& m : members)
    if (m.name.size() < 4 || m.name.compare(m.name.size() - 4, 4, ".npy") != 0)
      raise<format_error>(where, ": ", fname, ": member '", m.name,
                          "' is not a .npy array (np.savez writes only <key>.npy members)");
  labeled_dataset out;
  index dims = 0;
  const auto read_member = [&](const zip_member& m) {
    const std::string what = fname + ": array '" + m.name.substr(0, m.name.size() - 4) + "'";
    const auto array = parse_npy(m.data, where, what);
    append_npy_episodes(array, where, what, out.episodes, dims);
  };
  bool found_actions = false;
  for (const auto& m : members)
    if (m.name == "actions.npy") {
      read_member(m);
      found_actions = true;
    }
  if (!found_actions)
    for (const auto& m : members) read_member(m);
  out.columns = default_columns(dims);
  return out;
}

}  // namespace detail

/// Reads a NumPy `.npy` file of actions: a 2-D array [N, D] is one episode, a 3-D array [E, N, D] is E episodes
/// of equal length.
/// @param file  the .npy file; the dataset's name is the parent folder for `.../<set>/actions.npy`, else the stem
/// @returns     the episodes as double; columns "a0".."a{D-1}"
/// @throws format_error  naming the file, the array and its shape: not a .npy file, unsupported version (only 1.0,
///                       2.0, 3.0) or dtype (only <f8, <f4, integers; big-endian forms too), rank other than 2 or 3,
///                       a zero-sized dimension, truncated data or trailing bytes, NaN/Inf, integers beyond 2^53
/// @see NumPy's "NEP 1 — A simple file format for NumPy arrays" (numpy.lib.format)
template <class = void>
[[nodiscard]] inline labeled_dataset read_npy(const std::filesystem::path& file) {
  constexpr std::string_view where = "acttok::read_npy";
  const std::string bytes = detail::read_file_bytes(file, where);
  const std::string what = file.string();
  const auto array = detail::parse_npy(bytes, where, what);
  labeled_dataset out;
  out.name = detail::dataset_name_for(file);
  index dims = 0;
  detail::append_npy_episodes(array, where, what, out.episodes, dims);
  out.columns = detail::default_columns(dims);
  return out;
}

/// Reads a NumPy `.npz` archive written by `np.savez`. If it holds an array named `actions`, that array alone is
/// the data ([N, D] or [E, N, D]); otherwise every array is read in archive order (`np.savez(*episodes)` stores
/// arr_0, arr_1, ... in order) and each contributes its episodes ([N, D] is one, [E, N, D] is E).
/// @returns  the episodes as double; columns "a0".."a{D-1}"
/// @throws format_error  naming the file and the array: not a zip archive, DEFLATE members (save with np.savez, not
///                       np.savez_compressed), damaged members (CRC), non-.npy members, an empty archive, any .npy
///                       error of read_npy, D differing between arrays
template <class = void>
[[nodiscard]] inline labeled_dataset read_npz(const std::filesystem::path& file) {
  constexpr std::string_view where = "acttok::read_npz";
  const std::string bytes = detail::read_file_bytes(file, where);
  auto out = detail::parse_npz(bytes, where, file.string());
  out.name = detail::dataset_name_for(file);
  return out;
}

}  // namespace acttok
