// SPDX-License-Identifier: Apache-2.0
// acttok: BPE benchmarks: HF-exact training on random walks, native and Hugging Face compatible encode/decode.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "acttok/codec/bpe.hpp"
#include "acttok/codec/detail/bpe_engine.hpp"
#include "acttok/codec/hf_bpe.hpp"

namespace {

using acttok::symbol;
using acttok::token_id;

// Random walks over [0, values): the BPE training input (20,000 × 700 over 61 values). Walks
// have long runs of similar values, so merges keep finding pairs for thousands of steps.
std::vector<std::vector<symbol>> walks(std::size_t count, std::size_t length, symbol values, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<symbol>> out(count);
  for (auto& w : out) {
    symbol x = values / 2;
    w.reserve(length);
    for (std::size_t i = 0; i < length; ++i) {
      x = std::clamp<symbol>(x + static_cast<symbol>(rng() % 3) - 1, 0, values - 1);
      w.push_back(x);
    }
  }
  return out;
}

// FAST-like chunks: mostly zeros and small magnitudes (high DCT frequencies), a few larger low-frequency values.
std::vector<std::vector<symbol>> fast_chunks(std::size_t count, std::size_t length, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::vector<symbol>> out(count);
  for (auto& c : out) {
    for (std::size_t i = 0; i < length; ++i) {
      const double scale = 40.0 / (1.0 + static_cast<double>(i / 7));  // 7 dims per frequency row
      c.push_back(std::clamp(static_cast<symbol>(std::lround(g(rng) * scale)), -120, 120));
    }
  }
  return out;
}

void set_rates(benchmark::State& state, double chunks, double symbols) {
  const auto n = static_cast<double>(state.iterations());
  state.counters["chunks/s"] = benchmark::Counter(n * chunks, benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(n * symbols, benchmark::Counter::kIsRate);
}

// Training: words × 700 symbols, vocab 1024 / min_frequency 2 (FAST's settings); threads = range(1).
void BM_BpeTrain(benchmark::State& state) {
  const auto count = static_cast<std::size_t>(state.range(0));
  const auto data = walks(count, 700, 61, 42);
  std::vector<acttok::detail::bpe_word> words;
  for (const auto& w : data) words.push_back({std::vector<token_id>(w.begin(), w.end()), 1});
  acttok::detail::bpe_train_options o{1024};
  o.threads = static_cast<unsigned>(state.range(1));
  for (auto _ : state) {
    auto model = acttok::detail::train_bpe(words, 61, o);
    benchmark::DoNotOptimize(model);
  }
  set_rates(state, static_cast<double>(count), static_cast<double>(count * 700));
}
BENCHMARK(BM_BpeTrain)
    ->Args({1000, 1})
    ->Args({5000, 1})
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->Unit(benchmark::kMillisecond);

// The HF default settings the engine comparison uses: vocab 30000, min_frequency 0 (29,939 merges on 20k walks).
void BM_BpeTrainVocab30k(benchmark::State& state) {
  const auto count = static_cast<std::size_t>(state.range(0));
  const auto data = walks(count, 700, 61, 42);
  std::vector<acttok::detail::bpe_word> words;
  for (const auto& w : data) words.push_back({std::vector<token_id>(w.begin(), w.end()), 1});
  acttok::detail::bpe_train_options o{30000};
  o.min_frequency = 0;
  o.threads = 2;
  for (auto _ : state) {
    auto model = acttok::detail::train_bpe(words, 61, o);
    benchmark::DoNotOptimize(model);
  }
  set_rates(state, static_cast<double>(count), static_cast<double>(count * 700));
}
BENCHMARK(BM_BpeTrainVocab30k)->Arg(2000)->Arg(20000)->Unit(benchmark::kMillisecond)->Iterations(1);

// A codec trained on FAST-like chunks of range(0) symbols (e.g. 10 steps × 7 dims = 70); encode/decode cycle
// through 1000 other chunks.
struct fitted {
  std::vector<std::vector<symbol>> chunks;
  acttok::bpe native;
  acttok::hf_bpe hf;
  std::vector<std::vector<token_id>> native_codes, hf_codes;
  explicit fitted(std::size_t length) : native(acttok::bpe::options{1024, 2}) {
    const auto train = fast_chunks(4000, length, 7);
    acttok::codec_fit_context ctx;
    ctx.alphabet = acttok::symbol_range{-120, 120};
    native.fit(train, ctx);
    hf.fit(train, ctx);
    chunks = fast_chunks(1000, length, 8);
    for (const auto& c : chunks) native_codes.push_back(native.encode(c));
    for (const auto& c : chunks) hf_codes.push_back(hf.encode(c));
  }
};

const fitted& model_for(std::size_t length) {
  static const fitted f70(70), f350(350);
  return length == 70 ? f70 : f350;
}

void BM_BpeEncodeNative(benchmark::State& state) {
  const auto& f = model_for(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0, symbols = 0;
  for (auto _ : state) {
    const auto& c = f.chunks[i++ % f.chunks.size()];
    benchmark::DoNotOptimize(f.native.encode(c));
    symbols += c.size();
  }
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(static_cast<double>(symbols), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BpeEncodeNative)->Arg(70)->Arg(350);

void BM_BpeDecodeNative(benchmark::State& state) {
  const auto& f = model_for(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0, symbols = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % f.chunks.size();
    benchmark::DoNotOptimize(f.native.try_decode(f.native_codes[k]));
    symbols += f.chunks[k].size();
  }
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(static_cast<double>(symbols), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BpeDecodeNative)->Arg(70)->Arg(350);

void BM_BpeEncodeHf(benchmark::State& state) {
  const auto& f = model_for(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0, symbols = 0;
  for (auto _ : state) {
    const auto& c = f.chunks[i++ % f.chunks.size()];
    benchmark::DoNotOptimize(f.hf.encode(c));
    symbols += c.size();
  }
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(static_cast<double>(symbols), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BpeEncodeHf)->Arg(70)->Arg(350);

void BM_BpeDecodeHf(benchmark::State& state) {
  const auto& f = model_for(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0, symbols = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % f.chunks.size();
    benchmark::DoNotOptimize(f.hf.try_decode(f.hf_codes[k]));
    symbols += f.chunks[k].size();
  }
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(static_cast<double>(symbols), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BpeDecodeHf)->Arg(70)->Arg(350);

}  // namespace
