// SPDX-License-Identifier: Apache-2.0
// acttok: constrained decoding per token: fill the next-token mask (bool, float or bitset) and advance the state,
// along real codes of fitted FAST (native BPE), Hugging Face FAST and binning tokenizers (synthetic 7-D data, H = 10).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "acttok/data/synthetic.hpp"
#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"
#include "acttok/runtime/constrained.hpp"

namespace {

using namespace acttok;

const dataset<double>& data() {
  static const dataset<double> d = [] {
    synthetic_options so;
    so.episodes = 20;
    dataset<double> out = generate_synthetic(so).episodes;
    for (auto& e : out) e = (e.array() * 0.5).matrix();  // about [-1, 1] for the Hugging Face FAST (no normalizer)
    return out;
  }();
  return d;
}

// A fitted tokenizer, its constraint at H = 10, and the codes of the first episodes' chunks.
struct setup {
  std::shared_ptr<const code_constraint> constraint;
  std::vector<std::vector<token_id>> codes;
  std::size_t tokens = 0;
};

template <class Tok>
setup make_setup(Tok tok) {
  tok.fit(data());
  setup s;
  s.constraint = std::make_shared<const code_constraint>(make_code_constraint(tok, acttok::index{10}));
  for (int e = 0; e < 3; ++e)
    for (const auto& c : tok.chunk(data()[std::size_t(e)])) {
      s.codes.push_back(tok.encode(c));
      s.tokens += s.codes.back().size();
    }
  return s;
}

const setup& fast_setup() {
  static const setup s = make_setup(make_fast({.horizon = 10, .vocab_size = 1024}));
  return s;
}
const setup& hf_setup() {
  static const setup s = make_setup(make_fast_hf({.horizon = 10, .vocab_size = 1024}));
  return s;
}
const setup& binning_setup() {
  static const setup s = make_setup(make_binning({.horizon = 10}));
  return s;
}

// Per token: one mask fill, then advance by the code's next token (what a sampler does around its own sampling).
template <class M>
void walk_codes(benchmark::State& state, const setup& s) {
  const std::int64_t v = s.constraint->vocab_size();
  std::vector<M> values(std::size_t(v + 1));
  std::unique_ptr<bool[]> bools(new bool[std::size_t(v + 1)]());
  std::vector<std::uint64_t> bits(std::size_t((v + 64) / 64));
  for (auto _ : state) {
    for (const auto& code : s.codes) {
      constraint_state st = s.constraint->start();
      for (const token_id t : code) {
        mask_summary m;
        if constexpr (std::is_same_v<M, bool>) m = st.fill(std::span<bool>(bools.get(), std::size_t(v + 1)));
        else if constexpr (std::is_same_v<M, float>) m = st.fill(std::span<float>(values));
        else m = st.fill(std::span<std::uint64_t>(bits));
        benchmark::DoNotOptimize(m);
        st.advance(t);
      }
      benchmark::DoNotOptimize(st.is_complete());
    }
  }
  state.counters["ns/token"] = benchmark::Counter(double(s.tokens), benchmark::Counter::kIsIterationInvariantRate |
                                                                         benchmark::Counter::kInvert);
  state.counters["vocab"] = double(v);
  state.counters["tokens/code"] = double(s.tokens) / double(s.codes.size());
}

// Advance alone (O(1) per token), for the state's own cost.
void advance_only(benchmark::State& state, const setup& s) {
  for (auto _ : state) {
    for (const auto& code : s.codes) {
      constraint_state st = s.constraint->start();
      for (const token_id t : code) st.advance(t);
      benchmark::DoNotOptimize(st.state());
    }
  }
  state.counters["ns/token"] = benchmark::Counter(double(s.tokens), benchmark::Counter::kIsIterationInvariantRate |
                                                                         benchmark::Counter::kInvert);
}

void BM_FastMaskBool(benchmark::State& state) { walk_codes<bool>(state, fast_setup()); }
void BM_FastMaskFloat(benchmark::State& state) { walk_codes<float>(state, fast_setup()); }
void BM_FastMaskBits(benchmark::State& state) { walk_codes<std::uint64_t>(state, fast_setup()); }
void BM_FastAdvance(benchmark::State& state) { advance_only(state, fast_setup()); }
void BM_HfMaskBool(benchmark::State& state) { walk_codes<bool>(state, hf_setup()); }
void BM_HfMaskFloat(benchmark::State& state) { walk_codes<float>(state, hf_setup()); }
void BM_HfMaskBits(benchmark::State& state) { walk_codes<std::uint64_t>(state, hf_setup()); }
void BM_HfAdvance(benchmark::State& state) { advance_only(state, hf_setup()); }
void BM_BinningMaskFloat(benchmark::State& state) { walk_codes<float>(state, binning_setup()); }

BENCHMARK(BM_FastMaskBool);
BENCHMARK(BM_FastMaskFloat);
BENCHMARK(BM_FastMaskBits);
BENCHMARK(BM_FastAdvance);
BENCHMARK(BM_HfMaskBool);
BENCHMARK(BM_HfMaskFloat);
BENCHMARK(BM_HfMaskBits);
BENCHMARK(BM_HfAdvance);
BENCHMARK(BM_BinningMaskFloat);

}  // namespace
