// SPDX-License-Identifier: Apache-2.0
// acttok: dataset-level parallelism (fit, batch encode/decode, BPE training scans) on one persistent thread pool.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#define ACTTOK_POOL_FORK_AWARE 1
#else
#define ACTTOK_POOL_FORK_AWARE 0
#endif

namespace acttok::detail {

/// Worker count for `requested` threads: 0 means all hardware threads; never more than the items.
[[nodiscard]] inline unsigned worker_count(unsigned requested, std::size_t items) {
  unsigned n = requested != 0 ? requested : std::max(1U, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(items, 1)));
}

/// The process's worker threads, started on first use and kept until exit: a job costs a wake-up (microseconds)
/// instead of a thread start per worker, so batches of a millisecond and the several parallel steps of a small fit
/// still gain from more cores. One job runs at a time; a job submitted while another runs, or from inside a job,
/// runs on the submitting thread alone (correct, only not parallel), so nesting and concurrent callers never
/// deadlock. A child process made by fork() has none of the workers: its jobs run on the calling thread (a
/// DataLoader-style worker process keeps working instead of waiting forever).
class thread_pool {
 public:
  /// Largest number of threads one job may use (the caller included).
  static constexpr unsigned max_threads = 256;

  [[nodiscard]] static thread_pool& shared() {
    static thread_pool pool;
    return pool;
  }

  /// Calls task(i) for every i in [0, tasks), spread over up to `threads` threads (the caller is one of them; 0 =
  /// all hardware threads), in no fixed order. The first exception thrown by a task is rethrown here once every
  /// thread has stopped; tasks not yet started then are skipped.
  template <class F>
  void run(std::size_t tasks, unsigned threads, F&& task) {
    if (tasks == 0) return;
    const unsigned want = std::min(worker_count(threads, tasks), max_threads);
    std::unique_lock dispatch(dispatch_, std::defer_lock);
    if (want <= 1 || inside_job() || forked() || !dispatch.try_lock()) {
      const job_scope scope;
      for (std::size_t i = 0; i < tasks; ++i) task(i);
      return;
    }
    job j;
    j.tasks = tasks;
    j.context = &task;
    j.invoke = [](void* context, std::size_t i) { (*static_cast<std::remove_reference_t<F>*>(context))(i); };
    {
      const std::lock_guard lock(state_);
      while (workers_.size() + 1 < want) {
        const auto w = static_cast<unsigned>(workers_.size());
        workers_.emplace_back([this, w] { work(w); });
      }
      j.helpers = want - 1;
      j.running = j.helpers;
      job_ = &j;
      ++generation_;
    }
    wake_.notify_all();
    {
      const job_scope scope;
      take_tasks(j);
    }
    std::unique_lock lock(state_);
    finished_.wait(lock, [&] { return j.running == 0; });
    job_ = nullptr;
    lock.unlock();
    if (j.error) std::rethrow_exception(j.error);
  }

  thread_pool(const thread_pool&) = delete;
  thread_pool& operator=(const thread_pool&) = delete;

  ~thread_pool() {
    if (forked()) {  // the workers are the parent's: nothing to join; their handles must not be destroyed
      static auto* parked = new std::vector<std::thread>();  // kept reachable, never destroyed
      *parked = std::move(workers_);
      return;
    }
    {
      const std::lock_guard lock(state_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  thread_pool() = default;

  [[nodiscard]] bool forked() const noexcept {
#if ACTTOK_POOL_FORK_AWARE
    return ::getpid() != owner_;
#else
    return false;
#endif
  }

  struct job {
    std::size_t tasks = 0;
    void* context = nullptr;
    void (*invoke)(void*, std::size_t) = nullptr;
    unsigned helpers = 0;  // workers 0 … helpers − 1 take part
    unsigned running = 0;  // helpers still taking tasks (guarded by state_)
    std::atomic<std::size_t> next{0};
    std::mutex error_mutex;
    std::exception_ptr error;
  };

  // Marks the thread as running a job's tasks, so that a nested run stays on it.
  struct job_scope {
    job_scope() { inside_job() = true; }
    ~job_scope() { inside_job() = false; }
    job_scope(const job_scope&) = delete;
    job_scope& operator=(const job_scope&) = delete;
  };
  static bool& inside_job() {
    thread_local bool inside = false;
    return inside;
  }

  static void take_tasks(job& j) {
    for (std::size_t i; (i = j.next.fetch_add(1, std::memory_order_relaxed)) < j.tasks;) {
      try {
        j.invoke(j.context, i);
      } catch (...) {
        const std::lock_guard lock(j.error_mutex);
        if (!j.error) j.error = std::current_exception();
        j.next.store(j.tasks, std::memory_order_relaxed);  // skip what has not started
      }
    }
  }

  void work(unsigned w) {
    inside_job() = true;  // for good: a worker never submits a job of its own
    std::uint64_t seen = 0;
    std::unique_lock lock(state_);
    while (true) {
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job* const j = job_;
      if (j == nullptr || w >= j->helpers) continue;
      lock.unlock();
      take_tasks(*j);
      lock.lock();
      if (--j->running == 0) finished_.notify_one();
    }
  }

  std::mutex dispatch_;  // held by the thread whose job runs
  std::mutex state_;     // guards everything below
  std::condition_variable wake_, finished_;
  std::vector<std::thread> workers_;
  std::uint64_t generation_ = 0;
  job* job_ = nullptr;
  bool stop_ = false;
#if ACTTOK_POOL_FORK_AWARE
  pid_t owner_ = ::getpid();  // the process whose threads these are
#endif
};

/// Calls fn(i) for i in [0, n) on up to `threads` threads (0 = all hardware threads) of the shared pool, in blocks
/// of consecutive indices taken as threads become free (so uneven items still balance). The first exception thrown
/// by any call is rethrown on the caller's thread after all threads stop (so errors are not lost in a worker).
template <class F>
void parallel_for(std::size_t n, unsigned threads, F&& fn) {
  const unsigned workers = worker_count(threads, n);
  if (workers <= 1 || n < 2) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  // A few blocks per thread: fewer hand-offs than one index at a time, and a slow block does not hold up the rest.
  const std::size_t blocks = std::min<std::size_t>(n, std::size_t{4} * workers);
  thread_pool::shared().run(blocks, workers, [&](std::size_t b) {
    for (std::size_t i = n * b / blocks, end = n * (b + 1) / blocks; i < end; ++i) fn(i);
  });
}

}  // namespace acttok::detail

#undef ACTTOK_POOL_FORK_AWARE
