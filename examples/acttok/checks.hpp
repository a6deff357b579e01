// SPDX-License-Identifier: Apache-2.0
// acttok tool: CLI11 checks for numeric options whose messages print their bounds as written (CLI11's PositiveNumber
// prints double's range in fixed notation, 300 digits long).
#pragma once

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>

namespace acttok::tool {

/// An integer in [1, max]: "Value 0 not in range 1 to 1024".
[[nodiscard]] inline CLI::Validator positive_up_to(std::int64_t max) { return CLI::Range(std::int64_t{1}, max); }

/// A finite number > 0: "Value -3 is not a finite number > 0".
[[nodiscard]] inline CLI::Validator positive_real() {
  return CLI::Validator(
      [](std::string& input) {
        double v = 0;
        const auto [end, ec] = std::from_chars(input.data(), input.data() + input.size(), v);
        if (ec != std::errc{} || end != input.data() + input.size() || !std::isfinite(v) || !(v > 0))
          return "Value " + input + " is not a finite number > 0";
        return std::string{};
      },
      "POSITIVE");
}

}  // namespace acttok::tool
