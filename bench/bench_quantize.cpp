// SPDX-License-Identifier: Apache-2.0
// acttok: quantization benchmarks (FAST's scale-and-round, its non-zero count, OpenVLA's uniform bins).
#include <benchmark/benchmark.h>

#include "acttok/quantize/scale_round.hpp"
#include "acttok/quantize/uniform_bins.hpp"

#include <random>
#include <vector>

namespace {

using acttok::index;
using acttok::matrix;

// Coefficient-like values: most small (high frequencies), a few large, so rounding gives FAST's mix of 0 and ±k.
template <class S>
matrix<S> coefficients(index rows, index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  matrix<S> x(rows, cols);
  for (index r = 0; r < rows; ++r)
    for (index c = 0; c < cols; ++c) x(r, c) = static_cast<S>(g(rng) / (1.0 + static_cast<double>(r)));
  return x;
}

void set_rates(benchmark::State& state, index h, index d) {
  const auto n = static_cast<double>(state.iterations());
  state.counters["chunks/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["symbols/s"] = benchmark::Counter(n * static_cast<double>(h * d), benchmark::Counter::kIsRate);
}

// round(γ·x) with the fitted-alphabet check (the default mode), one H×D chunk per call.
template <class S>
void BM_ScaleRoundQuantize(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const matrix<S> x = coefficients<S>(h, d, 1);
  acttok::scale_round q(10.0);
  const std::vector<acttok::matrix_d> fit{x.template cast<double>() * 1.5};
  q.fit(fit);  // an alphabet wide enough for x
  for (auto _ : state) benchmark::DoNotOptimize(q.quantize(x));
  set_rates(state, h, d);
}

void BM_ScaleRoundDequantize(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::scale_round q(10.0);
  const acttok::matrix_i s = q.quantize(coefficients<double>(h, d, 2));
  for (auto _ : state) benchmark::DoNotOptimize(q.dequantize(s));
  set_rates(state, h, d);
}

// Stable-FAST's complexity: non-zero symbols without materialising them.
void BM_ScaleRoundCountNonzero(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::matrix_d x = coefficients<double>(h, d, 3);
  const acttok::scale_round q(10.0);
  for (auto _ : state) benchmark::DoNotOptimize(q.count_nonzero<double>(x));
  set_rates(state, h, d);
}

// OpenVLA's 256 bins over [-1, 1] (np.digitize semantics), on values inside the range.
void BM_UniformBinsQuantize(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  acttok::matrix_d x(h, d);
  for (index i = 0; i < x.size(); ++i) x.data()[i] = u(rng);
  const acttok::uniform_bins q;
  for (auto _ : state) benchmark::DoNotOptimize(q.quantize(x));
  set_rates(state, h, d);
}

void BM_UniformBinsDequantize(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::uniform_bins q;
  acttok::matrix_i s(h, d);
  for (index i = 0; i < s.size(); ++i) s.data()[i] = static_cast<acttok::symbol>(1 + (i * 37) % 255);
  for (auto _ : state) benchmark::DoNotOptimize(q.dequantize(s));
  set_rates(state, h, d);
}

void shapes(benchmark::internal::Benchmark* b) { b->Args({1, 7})->Args({10, 7})->Args({50, 14})->ArgNames({"H", "D"}); }

}  // namespace

BENCHMARK_TEMPLATE(BM_ScaleRoundQuantize, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_ScaleRoundQuantize, double)->Apply(shapes);
BENCHMARK(BM_ScaleRoundDequantize)->Apply(shapes);
BENCHMARK(BM_ScaleRoundCountNonzero)->Apply(shapes);
BENCHMARK(BM_UniformBinsQuantize)->Apply(shapes);
BENCHMARK(BM_UniformBinsDequantize)->Apply(shapes);
