// SPDX-License-Identifier: Apache-2.0
// Test support: a minimal discrete codec (token = symbol − lo) to test the tokenizer without BPE.
#pragma once

#include "acttok/codec/concepts.hpp"

#include <vector>

namespace acttok::test {

struct offset_codec {
  using symbol_type = symbol;
  using code_type = token_id;
  static constexpr std::string_view kind = "offset_codec";
  symbol lo = 0, hi = -1;

  void fit(const std::vector<std::vector<symbol>>&, const codec_fit_context& ctx) {
    lo = ctx.alphabet->lo;
    hi = ctx.alphabet->hi;
  }
  std::vector<token_id> encode(std::span<const symbol> s) const {
    std::vector<token_id> out;
    for (symbol x : s) out.push_back(x - lo);
    return out;
  }
  result<std::vector<symbol>> try_decode(std::span<const token_id> c) const {
    std::vector<symbol> out;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c[i] < 0 || c[i] > hi - lo) return fail("offset_codec::decode: token ", c[i], " at position ", i);
      out.push_back(c[i] + lo);
    }
    return out;
  }
  std::int64_t vocab_size() const { return hi - lo + 1; }
  json to_json() const { return {{"kind", kind}, {"lo", lo}, {"hi", hi}}; }
  static offset_codec from_json(const json& j) { return {j.at("lo").get<symbol>(), j.at("hi").get<symbol>()}; }
};
static_assert(DiscreteCodec<offset_codec>);

}  // namespace acttok::test
