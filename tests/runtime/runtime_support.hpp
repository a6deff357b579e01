// SPDX-License-Identifier: Apache-2.0
// Test support for the runtime tests: small data to fit on, and a bool mask with contiguous storage.
#pragma once

#include "acttok/core/types.hpp"
#include "acttok/data/synthetic.hpp"

#include <cstdint>
#include <memory>
#include <span>

namespace acttok::test {

/// A bool mask (std::vector<bool> has no contiguous storage).
struct bool_mask {
  explicit bool_mask(std::int64_t n) : data(new bool[std::size_t(n)]()), size(std::size_t(n)) {}
  std::unique_ptr<bool[]> data;
  std::size_t size;
  [[nodiscard]] std::span<bool> span() const { return {data.get(), size}; }
  bool operator[](std::int64_t i) const { return data[std::size_t(i)]; }
};

/// Three dimensions of the synthetic 7-D data, within about [-1, 1] (the Hugging Face FAST has no normalizer).
inline const dataset<double>& small_data() {
  static const dataset<double> data = [] {
    synthetic_options so;
    so.episodes = 6;
    so.min_length = 60;
    so.max_length = 90;
    dataset<double> out;
    for (const auto& e : generate_synthetic(so).episodes) out.push_back((e.leftCols(3).array() * 0.5).matrix());
    return out;
  }();
  return data;
}

}  // namespace acttok::test
