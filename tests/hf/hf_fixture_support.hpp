// SPDX-License-Identifier: Apache-2.0
// Test support for tests/hf: the chunk generator and hash of tests/fixtures/generate_hf_fixtures.py, in C++.
#pragma once

#include "acttok/codec/hf_bpe.hpp"
#include "acttok/core/serialize.hpp"

#include "../support/data.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace acttok::test::hf {

/// mulberry32, bit for bit the generator script's `rng`.
struct mulberry32 {
  std::uint32_t a;
  std::uint32_t operator()() {
    a += 0x6D2B79F5u;
    std::uint32_t t = (a ^ (a >> 15)) * (a | 1u);
    t = (t + (t ^ (t >> 7)) * (t | 61u)) ^ t;
    return t ^ (t >> 14);
  }
};

inline std::uint32_t chunk_seed(std::uint32_t seed, std::uint32_t i) { return seed ^ ((i + 1u) * 0x9E3779B9u); }

inline const std::set<std::int64_t>& white_space() {
  static const std::set<std::int64_t> ws{9,      10,     11,     12,     13,     32,     0x85,   0xA0,   0x1680,
                                         0x2000, 0x2001, 0x2002, 0x2003, 0x2004, 0x2005, 0x2006, 0x2007, 0x2008,
                                         0x2009, 0x200A, 0x2028, 0x2029, 0x202F, 0x205F, 0x3000};
  return ws;
}

struct chunk {
  index dims = 0, horizon = 0;
  std::vector<symbol> symbols;
};

/// The script's `generate(g, i)`; `pool` is the fixture's "pool".
inline chunk generate(const json& g, std::uint32_t i, const std::vector<std::int64_t>& pool) {
  mulberry32 r{chunk_seed(g.at("seed").get<std::uint32_t>(), i)};
  const auto dims = g.at("dims").get<std::vector<std::int64_t>>();
  const auto horizons = g.at("horizons").get<std::vector<std::int64_t>>();
  const auto kind = g.at("kind").get<std::string>();
  const auto min_token = g.at("min_token").get<std::int64_t>();
  const auto amp = g.at("amp").get<std::int64_t>(), decay = g.at("decay").get<std::int64_t>();
  const auto zero0 = g.at("zero0").get<std::int64_t>(), zslope = g.at("zslope").get<std::int64_t>();
  const auto repeat = g.at("repeat").get<std::int64_t>(), shift = g.at("shift").get<std::int64_t>();
  chunk c;
  c.dims = dims[0] + std::int64_t(r() % std::uint32_t(dims[1] - dims[0] + 1));
  c.horizon = horizons[0] + std::int64_t(r() % std::uint32_t(horizons[1] - horizons[0] + 1));
  std::int64_t prev = 0;
  for (index k = 0; k < c.horizon; ++k) {
    for (index d = 0; d < c.dims; ++d) {
      const std::int64_t a = r() % 100u;
      const std::uint32_t b = r();
      std::int64_t v = 0;
      if (kind == "mix") {
        const std::int64_t off = a < repeat && !c.symbols.empty() ? prev : pool[b % pool.size()];
        v = min_token + off;
      } else {
        const std::int64_t s = (amp * 8) / (8 + k * decay);
        const std::int64_t z = std::min<std::int64_t>(97, zero0 + k * zslope);
        v = a < z || s == 0 ? 0 : std::int64_t(b % std::uint32_t(2 * s + 1)) - s;
        if (kind == "below") v -= shift;
      }
      const std::int64_t off = v - min_token;
      if (off >= 0xD800 && off <= 0xDFFF) v += 0x800;
      prev = std::max<std::int64_t>(v - min_token, 0);
      c.symbols.push_back(symbol(v));
    }
  }
  return c;
}

/// The script's `fixForLines` (training chunks of engine-trained tokenizers).
inline std::vector<symbol> fix_for_lines(std::vector<symbol> s, symbol min_token) {
  for (auto& v : s) {
    const std::int64_t off = std::max<std::int64_t>(std::int64_t{v} - min_token, 0);
    v = symbol(min_token + (off == 10 ? 11 : off));
  }
  if (white_space().count(std::int64_t{s.back()} - min_token) != 0) s.back() = symbol(min_token + 33);
  return s;
}

/// The script's `hash`: two FNV-1a 32 over the comma-joined decimals.
template <class T>
std::string hash(const std::vector<T>& values) {
  std::string s;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) s += ',';
    s += std::to_string(values[i]);
  }
  std::uint32_t h1 = 0x811C9DC5u, h2 = 0x01000193u ^ 0x5BD1E995u;
  for (const char ch : s) {
    h1 = (h1 ^ std::uint32_t(std::uint8_t(ch))) * 16777619u;
    h2 = (h2 ^ std::uint32_t(std::uint8_t(ch))) * 16777619u;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%08x%08x", h1, h2);
  return buf;
}

inline const json& fixtures() {
  static const json j = [] {
    std::ifstream in(fixture("hf_fixtures.json"));
    if (!in) return json();
    return json::parse(in);
  }();
  return j;
}

}  // namespace acttok::test::hf
