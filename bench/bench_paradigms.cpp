// SPDX-License-Identifier: Apache-2.0
// acttok: full encode/decode per paradigm (one chunk and batched, 1 and 2 threads), dataset-level fit scaling, and
// VQ nearest-code search.
#include <benchmark/benchmark.h>

#include "acttok/paradigms.hpp"

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using acttok::index;
using acttok::matrix_d;

// ---- data -------------------------------------------------------------------------------------------------------

// Episodes of the shared robosuite Panda dataset (7-D OSC deltas + gripper, 20 Hz) when it is there; otherwise
// smooth synthetic 7-D trajectories (a few random sinusoids per dimension plus noise) of the same size.
acttok::dataset<double> load_csv(const std::string& path) {
  acttok::dataset<double> out;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return out;
  std::vector<std::vector<double>> rows;
  long current = -1;
  const auto flush = [&] {
    if (rows.empty()) return;
    matrix_d ep(static_cast<index>(rows.size()), static_cast<index>(rows[0].size()));
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (std::size_t c = 0; c < rows[r].size(); ++c) ep(static_cast<index>(r), static_cast<index>(c)) = rows[r][c];
    out.push_back(std::move(ep));
    rows.clear();
  };
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    const long episode = std::stol(cell);
    std::getline(ss, cell, ',');  // t
    if (episode != current) flush();
    current = episode;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    rows.push_back(std::move(v));
  }
  flush();
  return out;
}

acttok::dataset<double> synthetic(index episodes, index steps, index dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  acttok::dataset<double> out;
  for (index e = 0; e < episodes; ++e) {
    matrix_d ep(steps, dims);
    for (index d = 0; d < dims; ++d) {
      const double f1 = 0.01 + 0.05 * u(rng), f2 = 0.05 + 0.2 * u(rng), p1 = 6.3 * u(rng), p2 = 6.3 * u(rng);
      for (index t = 0; t < steps; ++t)
        ep(t, d) = std::sin(f1 * static_cast<double>(t) + p1) + 0.3 * std::sin(f2 * static_cast<double>(t) + p2) +
                   noise(rng);
    }
    out.push_back(std::move(ep));
  }
  return out;
}

const acttok::dataset<double>& episodes() {
  static const acttok::dataset<double> data = [] {
    const std::string path = std::string(ACTTOK_SHARED_DATA_DIR) + "/robosuite_panda_osc/actions.csv";
    auto d = load_csv(path);
    return d.empty() ? synthetic(5, 745, 7, 1) : d;
  }();
  return data;
}

// Every chunk of length h (stride 1) of the dataset, raw space: the encode inputs.
std::vector<matrix_d> chunks_of(index h, std::size_t at_most) {
  std::vector<matrix_d> out;
  for (const auto& ep : episodes())
    for (index s = 0; s + h <= ep.rows() && out.size() < at_most; s += 3) out.push_back(ep.middleRows(s, h));
  return out;
}

// ---- fitted tokenizers (fitted once per process) -------------------------------------------------------------------

struct fast_case {
  static constexpr index horizon = 10;
  static acttok::fast make() { return acttok::make_fast({.horizon = 10, .stride = 2, .vocab_size = 1024}); }
};
struct binning_case {
  static constexpr index horizon = 1;
  static acttok::binning make() { return acttok::make_binning({}); }
};
struct vq_case {
  static constexpr index horizon = 8;
  static acttok::vq make() { return acttok::make_vq({.horizon = 8, .stride = 4, .layers = 4, .codes = 256, .iterations = 10}); }
};
struct fourier_case {
  static constexpr index horizon = 10;
  static acttok::fourier_flow make() { return acttok::make_fourier_flow({.horizon = 10, .stride = 2}); }
};
struct bspline_case {
  static constexpr index horizon = 10;
  static acttok::bspline_tokenizer make() { return acttok::make_bspline({.horizon = 10, .stride = 2}); }
};

template <class Case>
const auto& fitted() {
  static const auto tok = [] {
    auto t = Case::make();
    t.fit(episodes());
    return t;
  }();
  return tok;
}

template <class Case>
const std::vector<matrix_d>& inputs() {
  static const std::vector<matrix_d> in = chunks_of(Case::horizon, 4096);
  return in;
}

template <class Case>
const auto& codes() {
  static const auto c = fitted<Case>().encode_batch(inputs<Case>(), 1);
  return c;
}

void set_rates(benchmark::State& state, std::size_t chunks, index values_per_chunk) {
  const auto n = static_cast<double>(chunks) * static_cast<double>(state.iterations());
  state.counters["chunks/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["values/s"] = benchmark::Counter(n * static_cast<double>(values_per_chunk), benchmark::Counter::kIsRate);
}

// ---- encode / decode ----------------------------------------------------------------------------------------------

// One chunk per call, cycling through the dataset's chunks (normalize → transform → quantize → codec).
template <class Case>
void BM_Encode(benchmark::State& state) {
  const auto& tok = fitted<Case>();
  const auto& in = inputs<Case>();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tok.encode(in[i]));
    i = i + 1 == in.size() ? 0 : i + 1;
  }
  set_rates(state, 1, in[0].size());
}

template <class Case>
void BM_Decode(benchmark::State& state) {
  const auto& tok = fitted<Case>();
  const auto& c = codes<Case>();
  const acttok::decode_options opt{.horizon = Case::horizon};
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tok.decode(c[i], opt));
    i = i + 1 == c.size() ? 0 : i + 1;
  }
  set_rates(state, 1, inputs<Case>()[0].size());
}

// All chunks in one encode_batch call on range(0) threads. Rates use real time (two threads on an idle machine show
// as twice the rate); the CPU column is the whole process's (MeasureProcessCPUTime), so on a loaded machine equal
// CPU time for 1 and 2 threads shows the work was split without overhead even when the wall clock cannot.
template <class Case>
void BM_EncodeBatch(benchmark::State& state) {
  const auto& tok = fitted<Case>();
  const auto& in = inputs<Case>();
  const auto threads = static_cast<unsigned>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(tok.encode_batch(in, threads));
  set_rates(state, in.size(), in[0].size());
}

template <class Case>
void BM_DecodeBatch(benchmark::State& state) {
  const auto& tok = fitted<Case>();
  const auto& c = codes<Case>();
  const auto threads = static_cast<unsigned>(state.range(0));
  const acttok::decode_options opt{.horizon = Case::horizon};
  for (auto _ : state) benchmark::DoNotOptimize(tok.decode_batch(c, opt, threads));
  set_rates(state, c.size(), inputs<Case>()[0].size());
}

// Dataset-level fit on range(0) threads (normalize, chunk — Stable-FAST calibrates and grows its windows —, DCT,
// round, BPE training).
template <class Make>
void fit_bench(benchmark::State& state, Make make) {
  const auto threads = static_cast<unsigned>(state.range(0));
  for (auto _ : state) {
    auto t = make();
    t.fit(episodes(), {.threads = threads});
    benchmark::DoNotOptimize(t.vocab_size());
  }
  index steps = 0;
  for (const auto& ep : episodes()) steps += ep.rows();
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps) * static_cast<double>(state.iterations()),
                                                 benchmark::Counter::kIsRate);
}
void BM_FastFit(benchmark::State& state) { fit_bench(state, fast_case::make); }
void BM_StableFastFit(benchmark::State& state) {
  fit_bench(state, [] { return acttok::make_stable_fast({}); });
}

// ---- VQ nearest-code search ---------------------------------------------------------------------------------------

// For N vectors of the fitted dimension (8×7 = 56), the nearest of K = 256 codes of layer 0 (‖c‖² − 2x·c, argmin).
void BM_VqNearest(benchmark::State& state) {
  const auto& codec = fitted<vq_case>().codec();
  const index n = state.range(0);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.5);
  matrix_d x(n, codec.dim());
  for (index i = 0; i < x.size(); ++i) x.data()[i] = g(rng);
  for (auto _ : state) benchmark::DoNotOptimize(codec.nearest(0, x));
  state.counters["vectors/s"] = benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()),
                                                   benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Encode, fast_case);
BENCHMARK_TEMPLATE(BM_Decode, fast_case);
BENCHMARK_TEMPLATE(BM_EncodeBatch, fast_case)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_TEMPLATE(BM_DecodeBatch, fast_case)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_TEMPLATE(BM_Encode, binning_case);
BENCHMARK_TEMPLATE(BM_Decode, binning_case);
BENCHMARK_TEMPLATE(BM_EncodeBatch, binning_case)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_TEMPLATE(BM_Encode, vq_case);
BENCHMARK_TEMPLATE(BM_Decode, vq_case);
BENCHMARK_TEMPLATE(BM_EncodeBatch, vq_case)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_TEMPLATE(BM_Encode, fourier_case);
BENCHMARK_TEMPLATE(BM_Decode, fourier_case);
BENCHMARK_TEMPLATE(BM_Encode, bspline_case);
BENCHMARK_TEMPLATE(BM_Decode, bspline_case);
BENCHMARK(BM_FastFit)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StableFastFit)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VqNearest)->Arg(1)->Arg(256)->Arg(4096)->ArgName("N");
