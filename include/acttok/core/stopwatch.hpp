// SPDX-License-Identifier: Apache-2.0
// acttok: seconds on a steady clock, for the comparison engine's timings and the tool's reports.
#pragma once

#include <chrono>

namespace acttok {

/// Seconds on a steady clock since construction.
class stopwatch {
 public:
  [[nodiscard]] double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace acttok
