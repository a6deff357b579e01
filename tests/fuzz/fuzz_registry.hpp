// SPDX-License-Identifier: Apache-2.0
// acttok fuzz support: every registered paradigm, fitted once on the fuzz training data with small settings, for
// the registry's decode target and its seeds.
#pragma once

#include "acttok/any_tokenizer.hpp"
#include "fuzz_support.hpp"

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace acttok::fuzz {

/// The registered paradigm at `i` (modulo their count), fitted.
inline const any_tokenizer& registered_paradigm(std::size_t i) {
  static const std::vector<std::string> names = any_tokenizer::names();
  static std::vector<std::unique_ptr<any_tokenizer>> cache(names.size());
  static std::mutex mutex;
  const std::scoped_lock lock(mutex);
  auto& slot = cache[i % names.size()];
  if (!slot) {
    const json small = {{"horizon", 8}, {"stride", 2},     {"vocab_size", 160}, {"layers", 3},
                        {"codes", 16},  {"iterations", 8}, {"bins", 64}};
    auto tok = any_tokenizer::make_with(names[i % names.size()], small);
    tok.fit(training_data(), {.threads = 1});
    slot = std::make_unique<any_tokenizer>(std::move(tok));
  }
  return *slot;
}

/// How many paradigms are registered.
inline std::size_t registered_paradigm_count() { return any_tokenizer::names().size(); }

}  // namespace acttok::fuzz
