// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: direct-codec decode (binning with ids from 0, OpenVLA's ids from the vocabulary's end, and
// the B-spline tokenizer) on arbitrary token ids.
// Input: one byte choosing the tokenizer, one decode-options byte, then token ids in the fuzz_support format.
#include "fuzz_support.hpp"

namespace {
template <class Tok>
void run(const Tok& tok, const acttok::decode_options& opt, const std::vector<acttok::token_id>& ids, const char* who) {
  using namespace acttok::fuzz;
  exercise_codec(tok.codec(), ids, who);
  // direct is a bijection between the alphabet and the action ids: a code that decodes re-encodes to itself.
  if (const auto s = tok.codec().try_decode(ids); s && !tok.codec().settings().clip_out_of_range)
    require(tok.codec().encode(s.value()) == ids, who, "encode(decode(ids)) != ids");
  exercise_decode(tok, std::span<const acttok::token_id>(ids), opt, who);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const unsigned which = in.u8() % 3;
  const acttok::decode_options opt = read_options(in);
  const std::vector<acttok::token_id> ids = read_tokens(in);
  if (which == 0) run(fitted_binning(), opt, ids, "binning");
  if (which == 1) run(fitted_binning_openvla(), opt, ids, "binning_openvla");
  if (which == 2) run(fitted_bspline(), opt, ids, "bspline");
  return 0;
}
