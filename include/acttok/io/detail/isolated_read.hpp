// SPDX-License-Identifier: Apache-2.0
// acttok: run a file reader in a child process, so a crash in a third-party parsing library becomes an error.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/labeled_dataset.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#define ACTTOK_HAS_FORK 1
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

namespace acttok::detail {

/// The child's answer, written to the pipe: a status byte (0 data, 1 format_error, 2 other error), then for data the
/// name, the column names and the episodes (rows, cols, row-major doubles), for an error its message. Integers are
/// u64 and strings a u64 length then bytes, all in the host's byte order (parent and child are the same program).
class isolated_message {
 public:
  static constexpr std::uint8_t data = 0, format_failure = 1, other_failure = 2;

  static std::string encode(const labeled_dataset& d) {
    isolated_message m;
    m.out_.push_back(static_cast<char>(data));
    m.put_string(d.name);
    m.put(d.columns.size());
    for (const auto& c : d.columns) m.put_string(c);
    m.put(d.episodes.size());
    for (const auto& e : d.episodes) {
      m.put(static_cast<std::uint64_t>(e.rows()));
      m.put(static_cast<std::uint64_t>(e.cols()));
      m.out_.append(reinterpret_cast<const char*>(e.data()), static_cast<std::size_t>(e.size()) * sizeof(double));
    }
    return std::move(m.out_);
  }
  static std::string encode_error(std::uint8_t status, std::string_view message) {
    isolated_message m;
    m.out_.push_back(static_cast<char>(status));
    m.put_string(message);
    return std::move(m.out_);
  }

  /// Parses what the child sent; a short or inconsistent stream (the child died while writing) is a format_error.
  static labeled_dataset decode(std::string_view bytes, std::string_view where, std::string_view file) {
    reader r{bytes, where, file};
    const auto status = r.u8();
    if (status == format_failure) raise<format_error>(r.string());
    if (status == other_failure) raise<error>(r.string());
    if (status != data) r.fail("unknown status");
    labeled_dataset d;
    d.name = r.string();
    const std::uint64_t columns = r.count(8);
    for (std::uint64_t i = 0; i < columns; ++i) d.columns.push_back(r.string());
    const std::uint64_t episodes = r.count(16);
    for (std::uint64_t i = 0; i < episodes; ++i) {
      const std::uint64_t rows = r.u64(), cols = r.u64();
      if (cols == 0 || rows > r.left() / sizeof(double) / cols) r.fail("episode larger than the message");
      matrix_d e(static_cast<index>(rows), static_cast<index>(cols));
      r.bytes(e.data(), static_cast<std::size_t>(rows * cols) * sizeof(double));
      d.episodes.push_back(std::move(e));
    }
    if (r.left() != 0) r.fail("trailing bytes");
    return d;
  }

 private:
  void put(std::uint64_t v) { out_.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void put_string(std::string_view s) {
    put(s.size());
    out_.append(s);
  }

  struct reader {
    std::string_view in;
    std::string_view where, file;
    std::size_t pos = 0;
    [[noreturn]] void fail(std::string_view what) const {
      raise<format_error>(where, ": ", file, ": the reading process sent a malformed answer (", what, " at byte ",
                          pos, " of ", in.size(), ")");
    }
    [[nodiscard]] std::size_t left() const { return in.size() - pos; }
    void bytes(void* to, std::size_t n) {
      if (n > left()) fail("truncated");
      std::memcpy(to, in.data() + pos, n);
      pos += n;
    }
    std::uint8_t u8() {
      std::uint8_t v = 0;
      bytes(&v, 1);
      return v;
    }
    std::uint64_t u64() {
      std::uint64_t v = 0;
      bytes(&v, sizeof v);
      return v;
    }
    std::uint64_t count(std::size_t min_bytes_each) {  // a count the rest of the message can hold
      const std::uint64_t n = u64();
      if (n > left() / min_bytes_each) fail("count larger than the message");
      return n;
    }
    std::string string() {
      const std::uint64_t n = u64();
      if (n > left()) fail("truncated string");
      std::string s(in.substr(pos, static_cast<std::size_t>(n)));
      pos += static_cast<std::size_t>(n);
      return s;
    }
  };

  std::string out_;
};

#ifdef ACTTOK_HAS_FORK

/// Reads `file` with `read` in a forked child and returns what the child read. The child sends its result over a
/// pipe and exits with _exit (no atexit handlers, no stdio flush of the parent's buffers, no sanitizer leak check
/// of a process that only read a file). Before reading, the child restores the default action of the fatal
/// signals, so a crash inside the library kills the child outright (instead of running a sanitizer's or fuzzer's
/// handler meant for the parent) and the parent sees which signal it was.
/// @throws format_error naming `file`: the read failed in the child (its own format_error, passed on), the child was
///         killed by a signal (named), exited without an answer, or took longer than `timeout` (it is then killed)
/// @note fork() in a multi-threaded program copies only the calling thread: a lock another thread held at that
///       moment stays held in the child, so a child that needs it waits until the timeout. The reader here takes no
///       lock the parent's other threads hold, except malloc's, which glibc resets in the child.
template <class Read>
[[nodiscard]] labeled_dataset read_in_child(std::string_view where, const std::string& file, std::string_view library,
                                            std::chrono::milliseconds timeout, Read read) {
  int fds[2];
  if (::pipe(fds) != 0)
    raise<error>(where, ": ", file, ": cannot create a pipe for the reading process (", std::strerror(errno), ")");
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    raise<error>(where, ": ", file, ": cannot start the reading process (", std::strerror(err), ")");
  }
  if (pid == 0) {  // the child: read, answer, _exit; never return into the caller's code
    ::close(fds[0]);
    for (const int sig : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGSYS, SIGTRAP}) ::signal(sig, SIG_DFL);
    std::string answer;
    try {
      answer = isolated_message::encode(read());
    } catch (const format_error& e) {
      answer = isolated_message::encode_error(isolated_message::format_failure, e.what());
    } catch (const std::exception& e) {
      answer = isolated_message::encode_error(isolated_message::other_failure, e.what());
    }
    std::size_t sent = 0;
    while (sent < answer.size()) {
      const ssize_t n = ::write(fds[1], answer.data() + sent, answer.size() - sent);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) ::_exit(3);
      sent += static_cast<std::size_t>(n);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  // Read until the child closes its end (it exits) or the time is up; the pipe is drained while the child writes.
  std::string bytes;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  char buffer[1 << 16];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1LL << 30)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;  // the deadline is checked above
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out)
    raise<format_error>(where, ": ", file, ": reading did not finish within ", timeout.count(),
                        " ms and was stopped (a damaged file can make the ", library, " library loop)");
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::strsignal(sig);
    raise<format_error>(where, ": ", file, ": the ", library, " library crashed reading the file (signal ", sig, ", ",
                        name ? name : "unknown", "); the file is damaged or was crafted");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    raise<format_error>(where, ": ", file, ": the reading process exited with status ",
                        WIFEXITED(status) ? WEXITSTATUS(status) : -1, " without an answer");
  return isolated_message::decode(bytes, where, file);
}

#endif

}  // namespace acttok::detail
