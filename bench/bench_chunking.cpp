// SPDX-License-Identifier: Apache-2.0
// acttok: complexity-targeted chunking (Stable-FAST Algorithm 1) on each shared real dataset and level: the fast path
// against the naive grow-and-recount algorithm, with its DCT planned afresh for every window (Literal: a direct port
// of Algorithm 1) and with the library's cached plans (Naive: the same algorithm on the tokenizer's own measure).
// All three give the same windows (checked once per dataset and level here too).
#include <benchmark/benchmark.h>

#include "shared_data.hpp"

#include "acttok/chunk/complexity_targeted.hpp"
#include "acttok/codec/direct.hpp"
#include "acttok/io/csv.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/tokenizer.hpp"

#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace {

using acttok::complexity_level;
using acttok::index;
using acttok::matrix_d;

// The tokenizer only provides the measure (its dct2 + scale_round); the codec is irrelevant to chunking.
using measure_tokenizer = acttok::tokenizer<acttok::quantile_normalizer, acttok::complexity_targeted_chunker,
                                            acttok::dct2, acttok::scale_round, acttok::direct>;


struct prepared {
  measure_tokenizer tok;
  acttok::dataset<double> normalized;  // quantile-normalized, as the tokenizer chunks them
  index windows = 0;
};

// Fitted once per (dataset, level), or null when the dataset is absent.
const prepared* prepare(const std::string& name, complexity_level level) {
  static std::map<std::pair<std::string, int>, std::unique_ptr<prepared>> cache;
  auto& slot = cache[{name, static_cast<int>(level)}];
  if (slot) return slot.get();
  const std::filesystem::path file = acttok::bench::shared_dataset_file(name);
  if (!std::filesystem::is_regular_file(file)) return nullptr;
  const auto data = acttok::read_csv(file);
  slot = std::make_unique<prepared>();
  slot->tok = measure_tokenizer(acttok::quantile_normalizer{}, acttok::complexity_targeted_chunker::at_level(level),
                                acttok::dct2{}, acttok::scale_round{}, acttok::direct{});
  slot->tok.fit(data.episodes);
  for (const auto& e : data.episodes) slot->normalized.push_back(slot->tok.normalizer().normalize(e));
  for (const auto& e : slot->normalized) slot->windows += static_cast<index>(slot->tok.chunker().starts(e.rows()).size());
  return slot.get();
}

// Algorithm 1's complexity of one window with nothing cached: dct2's factorization planned for this window's length
// (the code path dct2 takes for lengths it does not cache), every coefficient rounded and counted.
struct uncached_measure {
  const measure_tokenizer* tok;
  acttok::index operator()(const matrix_d& chunk) const {
    const index h = chunk.rows(), d = chunk.cols();
    const acttok::detail::dct_plan<double> plan(h);
    matrix_d coeffs(h, d);
    acttok::detail::dct_forward<double>({&plan, chunk.data(), d, h * d, coeffs.data(), d, h * d, d, 1, h});
    return tok->quantizer().count_nonzero<double>(coeffs);
  }
};

enum class path { literal, naive, fast };

// range(0): dataset index, range(1): level.
void run(benchmark::State& state, path which) {
  const std::string name = acttok::bench::shared_datasets[state.range(0)];
  const auto level = static_cast<complexity_level>(state.range(1));
  const prepared* p = prepare(name, level);
  if (p == nullptr) {
    state.SkipWithError(("skipped: shared dataset " + name + " is absent").c_str());
    return;
  }
  const auto& k = p->tok.chunker();
  const auto naive_measure = [&](const matrix_d& c) { return p->tok.complexity(c); };
  const uncached_measure literal_measure{&p->tok};
  static std::map<std::pair<std::string, int>, bool> checked;
  if (!checked[{name, static_cast<int>(level)}]) {
    for (const auto& e : p->normalized) {
      const auto fast = k.windows(e, p->tok.measure());
      if (fast != acttok::detail::naive_targeted_windows(k, e, naive_measure) ||
          fast != acttok::detail::naive_targeted_windows(k, e, literal_measure)) {
        state.SkipWithError("the fast, naive and literal windows differ");
        return;
      }
    }
    checked[{name, static_cast<int>(level)}] = true;
  }
  for (auto _ : state) {
    for (const auto& e : p->normalized) {
      switch (which) {
        case path::literal: benchmark::DoNotOptimize(acttok::detail::naive_targeted_windows(k, e, literal_measure)); break;
        case path::naive: benchmark::DoNotOptimize(acttok::detail::naive_targeted_windows(k, e, naive_measure)); break;
        case path::fast: benchmark::DoNotOptimize(k.windows(e, p->tok.measure())); break;
      }
    }
  }
  state.SetLabel(name + " level " + std::to_string(state.range(1)) + " C=" + std::to_string(*k.target()));
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(p->windows) * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

void BM_ChunkLiteral(benchmark::State& state) { run(state, path::literal); }
void BM_ChunkNaive(benchmark::State& state) { run(state, path::naive); }
void BM_ChunkFast(benchmark::State& state) { run(state, path::fast); }

void datasets_and_levels(benchmark::internal::Benchmark* b) {
  for (int d = 0; d < 4; ++d)
    for (int level : {1, 2, 3, 4}) b->Args({d, level});
  b->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_ChunkLiteral)->Apply(datasets_and_levels);
BENCHMARK(BM_ChunkNaive)->Apply(datasets_and_levels);
BENCHMARK(BM_ChunkFast)->Apply(datasets_and_levels);
