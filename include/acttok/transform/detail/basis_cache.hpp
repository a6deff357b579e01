// SPDX-License-Identifier: Apache-2.0
// acttok: a thread-safe cache of per-length basis matrices (built once, never freed while the program runs).
#pragma once

#include "acttok/core/types.hpp"

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>

namespace acttok::detail {

/// Caches `Build{}(key)` for integer keys. Keys below `Direct` are read lock-free after their first build; larger
/// keys go through a mutex. Entries are immutable and live as long as the cache (a function-local static).
template <class Value, class Build, std::size_t Direct = 512>
class basis_cache {
 public:
  const Value& get(index key) {
    if (key >= 0 && static_cast<std::size_t>(key) < Direct) {
      auto& slot = direct_[static_cast<std::size_t>(key)];
      if (const Value* hit = slot.load(std::memory_order_acquire)) return *hit;
      const std::lock_guard lock(mutex_);
      if (const Value* hit = slot.load(std::memory_order_relaxed)) return *hit;
      const Value* built = store(key);
      slot.store(built, std::memory_order_release);
      return *built;
    }
    const std::lock_guard lock(mutex_);
    auto it = overflow_.find(key);
    if (it != overflow_.end()) return *it->second;
    return *store(key);
  }

 private:
  const Value* store(index key) {  // caller holds mutex_
    auto& owned = overflow_[key];
    if (!owned) owned = std::make_unique<const Value>(Build{}(key));
    return owned.get();
  }
  std::array<std::atomic<const Value*>, Direct> direct_{};
  std::map<index, std::unique_ptr<const Value>> overflow_;
  std::mutex mutex_;
};

}  // namespace acttok::detail
