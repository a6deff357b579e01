// SPDX-License-Identifier: Apache-2.0
// Thread safety: one fitted tokenizer of each paradigm, used const from many std::threads at once (encode and
// decode interleaved), gives exactly the single-threaded results. Run under ThreadSanitizer by `.ci/test --tsan`.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#if defined(__unix__) && !defined(__SANITIZE_THREAD__)
#include <csignal>
#include <sys/wait.h>
#include <unistd.h>
#define ACTTOK_TEST_FORK 1
#endif

#include "../support/walks.hpp"
#include "acttok/any_tokenizer.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"

using acttok::matrix_d;

namespace {

constexpr unsigned kThreads = 8;

using acttok::test::walks;

const acttok::dataset<double>& training() {
  static const auto data = walks(8, 60, 4, 11);
  return data;
}

bool same_bits(const matrix_d& a, const matrix_d& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0;
}

/// Chunks of three training episodes, cut by the tokenizer's own chunker (inside the fitted ranges, so every
/// paradigm encodes them and decodes its own codes).
template <class Tok>
std::vector<matrix_d> chunks_of(const Tok& tok) {
  std::vector<matrix_d> out;
  for (std::size_t e = 0; e < 3; ++e)
    for (auto& c : tok.chunk(training()[e])) out.push_back(std::move(c));
  return out;
}

/// Runs body(t) for t = 0 … kThreads − 1, each on its own thread; a start barrier makes the threads really overlap.
template <class F>
void run_together(F body) {
  std::atomic<unsigned> ready{0};
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < kThreads; ++t)
    pool.emplace_back([&, t] {
      ready.fetch_add(1);
      while (ready.load() < kThreads) std::this_thread::yield();
      body(t);
    });
  for (auto& th : pool) th.join();
}

/// Every thread walks all chunks from its own starting point, encoding and decoding each and comparing with the
/// single-threaded results. Returns the number of mismatches.
template <class Tok>
int hammer(const Tok& tok, const std::vector<matrix_d>& chunks, const std::vector<typename Tok::code>& codes,
           const std::vector<matrix_d>& decoded) {
  std::atomic<int> mismatches{0};
  run_together([&](unsigned t) {
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      const std::size_t i = (k + t * 7) % chunks.size();
      if (tok.encode(chunks[i]) != codes[i]) mismatches.fetch_add(1);
      const auto r = tok.try_decode(codes[i]);
      if (!r || !same_bits(r.value(), decoded[i])) mismatches.fetch_add(1);
    }
  });
  return mismatches.load();
}

template <class Tok>
void check_concurrent_use(const Tok& tok) {
  const auto chunks = chunks_of(tok);
  REQUIRE(chunks.size() >= 16);
  std::vector<typename Tok::code> codes;
  std::vector<matrix_d> decoded;
  for (const auto& c : chunks) {
    codes.push_back(tok.encode(c));
    decoded.push_back(tok.decode(codes.back()));
  }
  CHECK(hammer(tok, chunks, codes, decoded) == 0);

  // The batch forms on many workers agree with the single forms too.
  const auto batch = tok.encode_batch(chunks, kThreads);
  CHECK(batch == codes);
  const auto back = tok.decode_batch(codes, {}, kThreads);
  REQUIRE(back.size() == decoded.size());
  for (std::size_t i = 0; i < back.size(); ++i) CHECK(same_bits(back[i], decoded[i]));
}

template <class Tok>
Tok fitted(Tok tok) {
  tok.fit(training(), {.threads = 1});
  return tok;
}

}  // namespace

TEST_CASE("a fitted FAST tokenizer is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_fast({.horizon = 10, .stride = 3, .vocab_size = 256})));
}

TEST_CASE("a fitted FAST tokenizer with the Hugging Face codec is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_fast_hf({.horizon = 10, .stride = 3, .vocab_size = 256})));
}

TEST_CASE("a fitted VQ tokenizer is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_vq({.horizon = 6, .stride = 3, .layers = 3, .codes = 32})));
}

TEST_CASE("a fitted binning tokenizer is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_binning({.horizon = 4, .stride = 2})));
  check_concurrent_use(fitted(acttok::make_binning({.horizon = 1, .vocab_size = 32000})));
}

TEST_CASE("a fitted B-spline tokenizer is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_bspline({.horizon = 10, .stride = 3})));
}

TEST_CASE("a fitted Fourier flow tokenizer is safe to share between threads") {
  check_concurrent_use(fitted(acttok::make_fourier_flow({.horizon = 10, .stride = 3})));
}

TEST_CASE("DCT bases first built by many threads at once are the single-threaded ones") {
  // Lengths no other test uses, so the basis cache builds each one while all threads ask for it; lengths 600+
  // take the cache's locked overflow path, the others its lock-free slots. The expected values are computed
  // afterwards, single-threaded, from the same (now cached) bases. (Whole-pipeline encodes of such long chunks
  // would leave the fitted alphabet, so this drives the transform the tokenizers share.)
  const acttok::dct2 dct;
  const auto walk = walks(1, 700, 4, 13).front();
  const std::vector<acttok::index> lengths = {37, 41, 43, 47, 53, 59, 601, 613};
  std::vector<std::vector<matrix_d>> forward(kThreads), inverse(kThreads);
  std::vector<std::vector<acttok::matrix_f>> forward_f(kThreads);
  run_together([&](unsigned t) {
    for (std::size_t k = 0; k < lengths.size(); ++k) {
      const acttok::index n = lengths[(k + t) % lengths.size()];
      forward[t].push_back(dct.forward(matrix_d(walk.topRows(n))));
      forward_f[t].push_back(dct.forward(acttok::matrix_f(walk.topRows(n).cast<float>())));
      inverse[t].push_back(dct.inverse(forward[t].back(), n));
    }
  });
  for (unsigned t = 0; t < kThreads; ++t)
    for (std::size_t k = 0; k < lengths.size(); ++k) {
      const acttok::index n = lengths[(k + t) % lengths.size()];
      const matrix_d chunk = walk.topRows(n);
      CHECK(same_bits(forward[t][k], dct.forward(chunk)));
      CHECK(forward_f[t][k] == dct.forward(acttok::matrix_f(chunk.cast<float>())));
      CHECK(same_bits(inverse[t][k], dct.inverse(dct.forward(chunk), n)));
    }
}

TEST_CASE("fit on many threads gives the tokenizer fit on one") {
  for (const auto& name : acttok::any_tokenizer::names()) {
    CAPTURE(name);
    const acttok::json settings = {{"horizon", 8}, {"stride", 2}, {"vocab_size", 200}};
    auto one = acttok::any_tokenizer::make_with(name, settings);
    auto many = acttok::any_tokenizer::make_with(name, settings);
    one.fit(training(), {.threads = 1});
    many.fit(training(), {.threads = kThreads});
    CHECK(one.to_json().dump() == many.to_json().dump());
  }
}

TEST_CASE("one any_tokenizer shared by threads, each decoding and encoding") {
  auto tok = acttok::any_tokenizer::make("fast", {{"horizon", 10}, {"stride", 3}, {"vocab_size", 256}});
  tok.fit(training());
  const acttok::any_tokenizer& shared = tok;
  const auto chunks = shared.chunk(training()[5]);
  std::vector<acttok::any_code> codes;
  for (const auto& c : chunks) codes.push_back(shared.encode(c));
  std::atomic<int> mismatches{0};
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < kThreads; ++t)
    pool.emplace_back([&] {
      for (std::size_t i = 0; i < chunks.size(); ++i) {
        if (shared.encode(chunks[i]) != codes[i]) mismatches.fetch_add(1);
        if (!shared.try_decode(codes[i])) mismatches.fetch_add(1);
      }
    });
  for (auto& th : pool) th.join();
  CHECK(mismatches.load() == 0);
}

// ---- the shared pool behind parallel_for ------------------------------------------------------------------------

namespace {

/// How many times parallel_for(n, threads) calls each index.
std::vector<int> visits(std::size_t n, unsigned threads) {
  std::vector<std::atomic<int>> seen(n);
  acttok::detail::parallel_for(n, threads, [&](std::size_t i) { seen[i].fetch_add(1); });
  std::vector<int> out;
  for (auto& s : seen) out.push_back(s.load());
  return out;
}

}  // namespace

TEST_CASE("parallel_for calls every index exactly once, whatever the thread count") {
  for (const unsigned threads : {0U, 1U, 2U, 3U, kThreads})
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{1000}}) {
      CAPTURE(threads);
      CAPTURE(n);
      CHECK(visits(n, threads) == std::vector<int>(n, 1));
    }
}

TEST_CASE("parallel_for rethrows a worker's exception on the caller, and the pool keeps working") {
  const auto run = [] {
    acttok::detail::parallel_for(100, 4, [](std::size_t i) {
      if (i == 57) acttok::detail::raise<acttok::invalid_input>("item ", i, " is bad");
    });
  };
  CHECK_THROWS_WITH_AS(run(), "item 57 is bad", acttok::invalid_input);
  CHECK(visits(100, 4) == std::vector<int>(100, 1));
}

TEST_CASE("parallel_for nested in parallel_for, and called from many threads at once, completes every index") {
  std::vector<std::atomic<int>> seen(64 * 32);
  acttok::detail::parallel_for(64, 4, [&](std::size_t i) {
    acttok::detail::parallel_for(32, 4, [&](std::size_t j) { seen[i * 32 + j].fetch_add(1); });
  });
  int wrong = 0;
  for (auto& s : seen) wrong += s.load() != 1;
  CHECK(wrong == 0);

  std::atomic<int> mismatches{0};
  run_together([&](unsigned t) {
    for (int rep = 0; rep < 20; ++rep)
      if (visits(100 + t, 3) != std::vector<int>(100 + t, 1)) mismatches.fetch_add(1);
  });
  CHECK(mismatches.load() == 0);
}

#ifdef ACTTOK_TEST_FORK
// (Not under ThreadSanitizer, which does not support a multi-threaded parent's child.)
TEST_CASE("a child process made by fork() runs parallel_for on its own thread instead of waiting for the parent's") {
  REQUIRE(visits(100, 2) == std::vector<int>(100, 1));  // the pool's workers are started in the parent
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) _exit(visits(1000, 2) == std::vector<int>(1000, 1) ? 0 : 1);
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
      FAIL("the child's parallel_for did not finish within 20 s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(visits(100, 2) == std::vector<int>(100, 1));  // and the parent's pool still works
}
#endif
