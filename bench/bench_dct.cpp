// SPDX-License-Identifier: Apache-2.0
// acttok: DCT-II benchmarks (forward and inverse, float and double, one chunk and batched, per instruction set).
#include <benchmark/benchmark.h>

#include "acttok/transform/dct.hpp"
#include "acttok/transform/scipy_dct.hpp"

#include <random>

namespace {

using acttok::index;
using acttok::matrix;

template <class S>
matrix<S> random_rows(index rows, index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  matrix<S> x(rows, cols);
  for (index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<S>(u(rng));
  return x;
}

// Chunks per batch call: 256 chunks of 50×14 doubles are 1.4 MB in and out (L2/L3-resident, as a training or
// serving batch is); much larger batches measure the page faults of the fresh result instead of the transform.
constexpr index kBatch = 256;

void set_rates(benchmark::State& state, index chunks, index h, index d) {
  const auto n = static_cast<double>(chunks) * static_cast<double>(state.iterations());
  state.counters["chunks/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["values/s"] = benchmark::Counter(n * static_cast<double>(h * d), benchmark::Counter::kIsRate);
}

// One H×D chunk per call (allocates the result, as forward() does).
template <class S>
void BM_DctForward(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::dct2 t;
  const matrix<S> x = random_rows<S>(h, d, 1);
  for (auto _ : state) benchmark::DoNotOptimize(t.forward(x));
  set_rates(state, 1, h, d);
}

// kBatch chunks stacked as a [kBatch, H, D] array, one call.
// The same chunk through scipy_dct2 (SciPy's arithmetic, bit for bit; the Hugging Face compatible FAST's DCT).
template <class S>
void BM_ScipyDctForward(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::scipy_dct2 t;
  const matrix<S> x = random_rows<S>(h, d, 1);
  for (auto _ : state) benchmark::DoNotOptimize(t.forward(x));
  set_rates(state, 1, h, d);
}

template <class S>
void BM_DctForwardBatch(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::dct2 t;
  const matrix<S> x = random_rows<S>(kBatch * h, d, 2);
  for (auto _ : state) benchmark::DoNotOptimize(t.forward_batch(x, h));
  set_rates(state, kBatch, h, d);
}

template <class S>
void BM_DctInverse(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::dct2 t;
  const matrix<S> c = random_rows<S>(h, d, 3);
  for (auto _ : state) benchmark::DoNotOptimize(t.inverse(c, h));
  set_rates(state, 1, h, d);
}

template <class S>
void BM_DctInverseBatch(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const acttok::dct2 t;
  const matrix<S> c = random_rows<S>(kBatch * h, d, 4);
  for (auto _ : state) benchmark::DoNotOptimize(t.inverse_batch(c, h, h));
  set_rates(state, kBatch, h, d);
}

// The plain dense product basis(H)·chunk (Eigen), the textbook method: the baseline for the folded kernels.
template <class S>
void BM_DctDenseEigenBatch(benchmark::State& state) {
  const index h = state.range(0), d = state.range(1);
  const matrix<S>& b = acttok::dct2::basis<S>(h);
  const matrix<S> x = random_rows<S>(kBatch * h, d, 2);
  matrix<S> y(kBatch * h, d);
  for (auto _ : state) {
    for (index c = 0; c < kBatch; ++c) y.middleRows(c * h, h).noalias() = b * x.middleRows(c * h, h);
    benchmark::DoNotOptimize(y.data());
  }
  set_rates(state, kBatch, h, d);
}

// The headline case (50×14 double, batched) on each instruction set the CPU runs: 0 baseline, 1 AVX2, 2 AVX-512.
void BM_DctForwardBatchIsa(benchmark::State& state) {
  const auto wanted = static_cast<acttok::detail::simd_level>(state.range(0));
  const auto got = acttok::detail::set_simd_level(wanted);
  if (got != wanted) {
    acttok::detail::set_simd_level(acttok::detail::detected_simd_level());
    state.SkipWithError("instruction set not supported by this CPU");
    return;
  }
  const index h = 50, d = 14;
  const acttok::dct2 t;
  const matrix<double> x = random_rows<double>(kBatch * h, d, 2);
  for (auto _ : state) benchmark::DoNotOptimize(t.forward_batch(x, h));
  set_rates(state, kBatch, h, d);
  acttok::detail::set_simd_level(acttok::detail::detected_simd_level());
}

void shapes(benchmark::internal::Benchmark* b) { b->ArgsProduct({{10, 32, 50}, {7, 14, 32}})->ArgNames({"H", "D"}); }

}  // namespace

BENCHMARK_TEMPLATE(BM_DctForward, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctForward, double)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_ScipyDctForward, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_ScipyDctForward, double)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctForwardBatch, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctForwardBatch, double)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctInverse, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctInverse, double)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctInverseBatch, float)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctInverseBatch, double)->Apply(shapes);
BENCHMARK_TEMPLATE(BM_DctDenseEigenBatch, double)->Args({10, 7})->Args({50, 14})->ArgNames({"H", "D"});
BENCHMARK(BM_DctForwardBatchIsa)->DenseRange(0, 2)->ArgName("isa");
