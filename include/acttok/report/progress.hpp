// SPDX-License-Identifier: Apache-2.0
// acttok: a thread-safe progress bar for long work, drawn on a terminal's stderr and silent otherwise.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <ostream>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>

#if __has_include(<unistd.h>)
#include <unistd.h>
#endif

namespace acttok::report {

/// True when stderr is a terminal. Progress output is for people watching; in pipes, logs and CI it would only be
/// noise (and carriage returns garble files), so bars are silent there.
[[nodiscard]] inline bool stderr_is_terminal() noexcept {
#if __has_include(<unistd.h>)
  return ::isatty(STDERR_FILENO) == 1;
#else
  return false;
#endif
}

/// Options of a progress_bar.
struct progress_options {
  /// Where to draw; nullptr draws nothing. The constructor without options uses std::cerr when stderr is a
  /// terminal, else nullptr.
  std::ostream* out = nullptr;
  /// Nothing is drawn before this much time has passed, so work under a second never flickers a bar.
  std::chrono::milliseconds delay{1000};
  /// Minimum time between redraws (terminal output is slow; workers must not wait on it).
  std::chrono::milliseconds interval{100};
  /// Redraw from a background thread every `interval` too, so the elapsed time keeps moving during a long step
  /// that reports no progress of its own (e.g. fitting a BPE vocabulary).
  bool refresh_thread = true;
  /// Width of the bar itself in characters.
  int bar_width = 24;
};

/// A progress bar over `total` units of work: `label [#########.......]  45%  1234/2742  3.1s  status`.
/// advance() and set_status() may be called from any thread; one caller at a time redraws (others skip, never
/// block). The line is erased by finish() or the destructor, so the output that follows starts on a clean line.
class progress_bar {
 public:
  /// A bar on stderr when it is a terminal, else silent.
  progress_bar(std::string label, std::uint64_t total)
      : progress_bar(std::move(label), total, progress_options{stderr_is_terminal() ? &std::cerr : nullptr}) {}

  /// A bar with explicit options (tests pass their own stream and zero delay).
  progress_bar(std::string label, std::uint64_t total, progress_options opt)
      : label_(std::move(label)), total_(total), opt_(opt), start_(clock::now()), last_draw_(start_) {
    if (opt_.out != nullptr && opt_.refresh_thread)
      ticker_ = std::jthread([this](std::stop_token stop) {
        std::unique_lock lock(mutex_);
        while (!stop.stop_requested()) {
          wake_.wait_for(lock, stop, opt_.interval, [] { return false; });
          if (stop.stop_requested() || finished_) break;
          if (clock::now() - start_ >= opt_.delay) draw(clock::now());
        }
      });
  }

  progress_bar(const progress_bar&) = delete;
  progress_bar& operator=(const progress_bar&) = delete;
  ~progress_bar() { finish(); }

  /// Records `n` more units done and redraws if due.
  void advance(std::uint64_t n = 1) {
    done_.fetch_add(n, std::memory_order_relaxed);
    if (opt_.out == nullptr) return;
    const std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || finished_) return;
    const auto now = clock::now();
    if (now - start_ < opt_.delay || (drawn_ && now - last_draw_ < opt_.interval)) return;
    draw(now);
  }

  /// Short text after the counters, e.g. the step in progress ("fast: fitting"). Shown at the next redraw.
  void set_status(std::string status) {
    const std::lock_guard lock(mutex_);
    status_ = std::move(status);
  }

  /// Units done so far.
  [[nodiscard]] std::uint64_t done() const noexcept { return done_.load(std::memory_order_relaxed); }

  /// Erases the bar (if it was ever drawn) and stops drawing. Idempotent.
  void finish() {
    if (ticker_.joinable()) {
      ticker_.request_stop();
      ticker_.join();
    }
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (opt_.out != nullptr && drawn_) *opt_.out << "\r\x1b[2K" << std::flush;  // ANSI: erase the whole line
  }

 private:
  using clock = std::chrono::steady_clock;

  // Called with mutex_ held.
  void draw(clock::time_point now) {
    const auto done = done_.load(std::memory_order_relaxed);
    const double frac = total_ == 0 ? 1.0 : std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    const int filled = static_cast<int>(frac * opt_.bar_width);
    std::string line = "\r" + label_ + " [";
    line.append(static_cast<std::size_t>(filled), '#');
    line.append(static_cast<std::size_t>(opt_.bar_width - filled), '.');
    const double seconds = std::chrono::duration<double>(now - start_).count();
    std::array<char, 96> tail{};
    std::snprintf(tail.data(), tail.size(), "] %3d%%  %llu/%llu  %.1fs", static_cast<int>(frac * 100.0),
                  static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), seconds);
    line += tail.data();
    if (!status_.empty()) line += "  " + status_;
    *opt_.out << line << "\x1b[K" << std::flush;  // erase leftovers of a longer previous line
    drawn_ = true;
    last_draw_ = now;
  }

  std::string label_;
  std::string status_;
  std::uint64_t total_;
  progress_options opt_;
  clock::time_point start_;
  clock::time_point last_draw_;
  std::atomic<std::uint64_t> done_{0};
  std::mutex mutex_;
  std::condition_variable_any wake_;
  bool drawn_ = false;
  bool finished_ = false;
  std::jthread ticker_;  // last member: it must stop before the state it reads is destroyed
};

}  // namespace acttok::report
