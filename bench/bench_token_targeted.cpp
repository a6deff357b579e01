// SPDX-License-Identifier: Apache-2.0
// acttok: chunking speed of the token-targeted chunker against Stable-FAST's on each shared real dataset, both
// fitted as `acttok compare` fits them (H = 10, γ = 10, vocabulary 1024, its automatic training stride), both
// cutting every episode at that stride (one thread).
#include <benchmark/benchmark.h>

#include "shared_data.hpp"

#include "acttok/io/csv.hpp"
#include "acttok/paradigms.hpp"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace {

using acttok::index;


struct prepared {
  acttok::stable_fast stable;
  acttok::token_targeted targeted;
  acttok::dataset<double> normalized;  // by the Stable-FAST tokenizer's normalizer (both fit the same quantiles)
  index starts = 0;                    // windows per pass
};

// Fitted once per dataset, or null when it is absent.
const prepared* prepare(const std::string& name) {
  static std::map<std::string, std::unique_ptr<prepared>> cache;
  auto& slot = cache[name];
  if (slot) return slot.get();
  const std::filesystem::path file = acttok::bench::shared_dataset_file(name);
  if (!std::filesystem::is_regular_file(file)) return nullptr;
  const auto data = acttok::read_csv(file);
  index steps = 0;
  for (const auto& e : data.episodes) steps += e.rows();
  // acttok compare's automatic stride: training sets near 10,000 windows.
  const index stride = std::clamp<index>((steps + 9999) / 10000, 1, 10);
  slot = std::make_unique<prepared>();
  acttok::stable_fast_options s;
  s.chunker.stride = stride;
  s.symbols = acttok::out_of_range::saturate;
  slot->stable = acttok::make_stable_fast(s);
  slot->stable.fit(data.episodes);
  acttok::token_targeted_options t;
  t.chunker.stride = stride;
  t.symbols = acttok::out_of_range::saturate;
  slot->targeted = acttok::make_token_targeted(t);
  slot->targeted.fit(data.episodes);
  for (const auto& e : data.episodes) slot->normalized.push_back(slot->stable.normalizer().normalize(e));
  for (const auto& e : slot->normalized) slot->starts += static_cast<index>(slot->stable.chunker().starts(e.rows()).size());
  return slot.get();
}

template <class Tokenizer>
void run(benchmark::State& state, const Tokenizer& tok, const prepared& p, const std::string& label) {
  for (auto _ : state)
    for (const auto& e : p.normalized) benchmark::DoNotOptimize(tok.chunker().windows(e, tok.measure()));
  state.SetLabel(label);
  state.counters["chunks/s"] = benchmark::Counter(static_cast<double>(p.starts) * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

// range(0): dataset index.
void BM_ChunkStableFast(benchmark::State& state) {
  const std::string name = acttok::bench::shared_datasets[state.range(0)];
  const prepared* p = prepare(name);
  if (p == nullptr) return state.SkipWithError(("skipped: shared dataset " + name + " is absent").c_str());
  run(state, p->stable, *p, name + " C=" + std::to_string(*p->stable.chunker().target()));
}

void BM_ChunkTokenTargeted(benchmark::State& state) {
  const std::string name = acttok::bench::shared_datasets[state.range(0)];
  const prepared* p = prepare(name);
  if (p == nullptr) return state.SkipWithError(("skipped: shared dataset " + name + " is absent").c_str());
  run(state, p->targeted, *p, name + " T=" + std::to_string(*p->targeted.chunker().target()));
}

}  // namespace

BENCHMARK(BM_ChunkStableFast)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChunkTokenTargeted)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
