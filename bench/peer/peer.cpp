// SPDX-License-Identifier: Apache-2.0
// acttok: the acttok side of the peer comparison (bench/peer/run): DCT batches and BPE train/encode on files
// written by compare.py, timed inside the process, results written back for the agreement checks.
//
//   acttok_peer dct <x.f64> <n> <h> <d> <block> <reps> <out.f64>
//       [n, h, d] C-order doubles; forward_batch over blocks of `block` chunks; prints {"best_s", "median_s"}
//       (CPU seconds of the process, one thread)
//   acttok_peer bpe-train <seqs.i32> <vocab_size> <threads> <model.json>
//       seqs file: int32 count, then per sequence int32 length and the symbols; trains the native bpe codec
//       (min_frequency 0, like the Hugging Face trainer's default) and prints {"train_s", "merges", "vocab"}
//   acttok_peer bpe-encode <model.json> <seqs.i32> <reps> <pieces.i32>
//       encodes every sequence on one thread; writes, per sequence, its token count then each token's length in
//       symbols (the segmentation, comparable across engines whose ids differ); prints {"best_s", "median_s"}
//       (CPU seconds)
#include "acttok/codec/bpe.hpp"
#include "acttok/transform/dct.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using clock_type = std::chrono::steady_clock;
using acttok::index;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// CPU seconds of the whole process (all threads): on a shared machine this is the time the work took on the cores
// it got, where the wall clock also counts the time other programs had them.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <class T>
std::vector<T> read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  in.seekg(0, std::ios::end);
  const auto bytes = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  std::vector<T> v(bytes / sizeof(T));
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  return v;
}

template <class T>
void write_all(const std::string& path, const T* data, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::vector<std::vector<acttok::symbol>> read_sequences(const std::string& path) {
  const auto raw = read_all<std::int32_t>(path);
  std::vector<std::vector<acttok::symbol>> seqs(static_cast<std::size_t>(raw.at(0)));
  std::size_t p = 1;
  for (auto& s : seqs) {
    const auto len = static_cast<std::size_t>(raw.at(p++));
    s.assign(raw.begin() + static_cast<std::ptrdiff_t>(p), raw.begin() + static_cast<std::ptrdiff_t>(p + len));
    p += len;
  }
  return seqs;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run_dct(char** argv) {
  const std::string in_path = argv[2];
  const index n = std::stol(argv[3]), h = std::stol(argv[4]), d = std::stol(argv[5]), block = std::stol(argv[6]);
  const int reps = std::stoi(argv[7]);
  const auto x = read_all<double>(in_path);
  if (static_cast<index>(x.size()) != n * h * d) throw std::runtime_error("dct: input size does not match n·h·d");
  std::vector<double> y(x.size());
  const acttok::dct2 t;
  std::vector<double> times;
  for (int r = 0; r < reps; ++r) {
    const double c0 = cpu_seconds();
    for (index c = 0; c < n; c += block) {
      const index m = std::min(block, n - c);
      const Eigen::Map<const acttok::matrix_d> in(x.data() + c * h * d, m * h, d);
      const acttok::matrix_d out = t.forward_batch(in, h);
      if (r == 0) std::memcpy(y.data() + c * h * d, out.data(), sizeof(double) * static_cast<std::size_t>(out.size()));
      else asm volatile("" : : "r"(out.data()) : "memory");  // keep the result alive; copy only once
    }
    times.push_back(cpu_seconds() - c0);
  }
  write_all(argv[8], y.data(), y.size());
  std::printf("{\"best_s\": %.9f, \"median_s\": %.9f, \"simd\": %d}\n", *std::min_element(times.begin(), times.end()),
              median(times), static_cast<int>(acttok::detail::active_simd_level()));
  return 0;
}

int run_bpe_train(char** argv) {
  const auto seqs = read_sequences(argv[2]);
  const std::int64_t vocab = std::stoll(argv[3]);
  const auto threads = static_cast<unsigned>(std::stoul(argv[4]));
  acttok::symbol lo = std::numeric_limits<acttok::symbol>::max(), hi = std::numeric_limits<acttok::symbol>::min();
  for (const auto& s : seqs)
    for (const auto v : s) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  acttok::bpe codec(acttok::bpe::options{vocab, 0});
  const auto t0 = clock_type::now();
  const double c0 = cpu_seconds();
  codec.fit(seqs, acttok::codec_fit_context{0, acttok::symbol_range{lo, hi}, threads});
  const double train_s = seconds_since(t0), train_cpu_s = cpu_seconds() - c0;
  std::ofstream(argv[5]) << codec.to_json().dump() << "\n";
  std::printf("{\"train_s\": %.6f, \"train_cpu_s\": %.6f, \"merges\": %zu, \"vocab\": %lld, \"lo\": %d, "
              "\"hi\": %d}\n",
              train_s, train_cpu_s, codec.model().merges().size(), static_cast<long long>(codec.vocab_size()), lo, hi);
  return 0;
}

int run_bpe_encode(char** argv) {
  std::ifstream in(argv[2]);
  const acttok::bpe codec = acttok::bpe::from_json(acttok::json::parse(in));
  const auto seqs = read_sequences(argv[3]);
  const int reps = std::stoi(argv[4]);
  std::vector<std::vector<acttok::token_id>> codes(seqs.size());
  std::vector<double> times;
  for (int r = 0; r < reps; ++r) {
    const double c0 = cpu_seconds();
    for (std::size_t i = 0; i < seqs.size(); ++i) codes[i] = codec.encode(seqs[i]);
    times.push_back(cpu_seconds() - c0);
  }
  std::vector<std::int32_t> pieces;
  std::size_t symbols = 0;
  for (const auto& c : codes) {
    pieces.push_back(static_cast<std::int32_t>(c.size()));
    for (const auto id : c) pieces.push_back(static_cast<std::int32_t>(codec.model().expansion(id).size()));
  }
  for (const auto& s : seqs) symbols += s.size();
  write_all(argv[5], pieces.data(), pieces.size());
  std::printf("{\"best_s\": %.9f, \"median_s\": %.9f, \"symbols\": %zu}\n", *std::min_element(times.begin(), times.end()),
              median(times), symbols);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "dct" && argc == 9) return run_dct(argv);
    if (cmd == "bpe-train" && argc == 6) return run_bpe_train(argv);
    if (cmd == "bpe-encode" && argc == 6) return run_bpe_encode(argv);
    std::fprintf(stderr, "usage: see the comment at the top of bench/peer/peer.cpp\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "acttok_peer: %s\n", e.what());
    return 1;
  }
}
