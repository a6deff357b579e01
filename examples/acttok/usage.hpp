// SPDX-License-Identifier: Apache-2.0
// acttok tool: the usage_error exception (a command line that parsed but makes no sense), kept light for main.cpp.
#pragma once

#include <stdexcept>

namespace acttok::tool {

/// A command line that parsed but makes no sense (unknown paradigm name, horizon 0, ...): exit code 2, like
/// CLI11's own usage errors, so scripts can tell "you called me wrong" (2) from "your data is bad" (1).
class usage_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace acttok::tool
