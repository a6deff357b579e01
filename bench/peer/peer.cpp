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
//   acttok_peer chunks-encode <train.i32> <test.i32> <lo> <hi> <reps> <out_dir>
//       FAST-like chunks: fits the native bpe codec (vocab 1024, min_frequency 2) and hf_bpe (FAST's fit) on the
//       training chunks over the alphabet [lo, hi]; writes for the engine native_tokenizer.json (the native merges
//       over one CJK character per base id, whitespace split: a chunk is one word) and hf_tokenizer.json, the test
//       chunks as the engine's input strings (native_lines.json, hf_lines.json), and each codec's ids
//       (native_ids.i32, hf_ids.i32: per chunk its token count, then the ids); times encode of every test chunk on
//       one thread, prints {"native": {"best_s", "median_s"}, "hf": {...}, "symbols"} (CPU seconds)
#include "acttok/codec/bpe.hpp"
#include "acttok/codec/hf/files.hpp"
#include "acttok/codec/hf_bpe.hpp"
#include "acttok/transform/dct.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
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

// Base id b of the native codec as the engine's character: U+4E00 + b (CJK, never whitespace), as compare.py.
std::string native_chars(std::span<const acttok::token_id> base) {
  std::string s;
  for (const auto b : base) acttok::hf::append_utf8(static_cast<char32_t>(0x4E00 + b), s);
  return s;
}

// The native codec as an engine tokenizer.json: same ids (base ids, then merge results), same merges in rank order.
acttok::json native_tokenizer_json(const acttok::bpe& codec) {
  const auto& model = codec.model();
  acttok::json vocab = acttok::json::object();
  for (acttok::token_id t = 0; t < model.vocab_size(); ++t) vocab[native_chars(model.expansion(t))] = t;
  acttok::json merges = acttok::json::array();
  for (const auto& m : model.merges())
    merges.push_back({native_chars(model.expansion(m.left)), native_chars(model.expansion(m.right))});
  return {{"version", "1.0"},
          {"truncation", nullptr},
          {"padding", nullptr},
          {"added_tokens", acttok::json::array()},
          {"normalizer", nullptr},
          {"pre_tokenizer", {{"type", "WhitespaceSplit"}}},
          {"post_processor", nullptr},
          {"decoder", nullptr},
          {"model",
           {{"type", "BPE"},
            {"dropout", nullptr},
            {"unk_token", nullptr},
            {"continuing_subword_prefix", nullptr},
            {"end_of_word_suffix", nullptr},
            {"fuse_unk", false},
            {"byte_fallback", false},
            {"ignore_merges", false},
            {"vocab", vocab},
            {"merges", merges}}}};
}

template <class Codec>
std::pair<double, double> time_encode(const Codec& codec, const std::vector<std::vector<acttok::symbol>>& chunks,
                                      int reps, std::vector<std::vector<acttok::token_id>>& codes) {
  std::vector<double> times;
  codes.assign(chunks.size(), {});
  for (int r = 0; r < reps; ++r) {
    const double c0 = cpu_seconds();
    for (std::size_t i = 0; i < chunks.size(); ++i) codes[i] = codec.encode(chunks[i]);
    times.push_back(cpu_seconds() - c0);
  }
  return {*std::min_element(times.begin(), times.end()), median(times)};
}

void write_codes(const std::string& path, const std::vector<std::vector<acttok::token_id>>& codes) {
  std::vector<std::int32_t> flat;
  for (const auto& c : codes) {
    flat.push_back(static_cast<std::int32_t>(c.size()));
    flat.insert(flat.end(), c.begin(), c.end());
  }
  write_all(path, flat.data(), flat.size());
}

int run_chunks_encode(char** argv) {
  const auto train = read_sequences(argv[2]);
  const auto test = read_sequences(argv[3]);
  const acttok::symbol_range range{static_cast<acttok::symbol>(std::stol(argv[4])),
                                   static_cast<acttok::symbol>(std::stol(argv[5]))};
  const int reps = std::stoi(argv[6]);
  const std::string dir = argv[7];
  acttok::codec_fit_context ctx;
  ctx.alphabet = range;
  acttok::bpe native(acttok::bpe::options{1024, 2});
  native.fit(train, ctx);
  acttok::hf_bpe hf;
  hf.fit(train, ctx);
  std::ofstream(dir + "/native_tokenizer.json") << native_tokenizer_json(native).dump() << "\n";
  acttok::hf::write_tokenizer_json(hf, dir + "/hf_tokenizer.json");
  acttok::json native_lines = acttok::json::array(), hf_lines = acttok::json::array();
  std::vector<acttok::token_id> base;
  for (const auto& c : test) {
    base.clear();
    for (const auto x : c) base.push_back(x - range.lo);
    native_lines.push_back(native_chars(base));
    std::string s;  // FAST's chr(x - min_token), clamped at 0
    for (const auto x : c) acttok::hf::append_utf8(static_cast<char32_t>(std::max(0, x - hf.min_token())), s);
    hf_lines.push_back(s);
  }
  std::ofstream(dir + "/native_lines.json") << native_lines.dump() << "\n";
  std::ofstream(dir + "/hf_lines.json") << hf_lines.dump() << "\n";
  std::vector<std::vector<acttok::token_id>> native_codes, hf_codes;
  const auto [nb, nm] = time_encode(native, test, reps, native_codes);
  const auto [hb, hm] = time_encode(hf, test, reps, hf_codes);
  write_codes(dir + "/native_ids.i32", native_codes);
  write_codes(dir + "/hf_ids.i32", hf_codes);
  std::size_t symbols = 0;
  for (const auto& c : test) symbols += c.size();
  std::printf("{\"native\": {\"best_s\": %.9f, \"median_s\": %.9f, \"monotone\": %s}, \"hf\": {\"best_s\": %.9f, "
              "\"median_s\": %.9f}, \"symbols\": %zu}\n",
              nb, nm, native.model().rank_monotone() ? "true" : "false", hb, hm, symbols);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "dct" && argc == 9) return run_dct(argv);
    if (cmd == "bpe-train" && argc == 6) return run_bpe_train(argv);
    if (cmd == "bpe-encode" && argc == 6) return run_bpe_encode(argv);
    if (cmd == "chunks-encode" && argc == 8) return run_chunks_encode(argv);
    std::fprintf(stderr, "usage: see the comment at the top of bench/peer/peer.cpp\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "acttok_peer: %s\n", e.what());
    return 1;
  }
}
