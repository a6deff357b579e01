// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: Hugging Face compatible BPE decode (strict and reference) on arbitrary token ids: unknown and
// negative ids, byte-level tokens that concatenate to invalid UTF-8, surrogates, overlong forms.
// Input: one decode-options byte, then token ids in the fuzz_support token format.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const acttok::decode_options opt = read_options(in);
  const std::vector<acttok::token_id> ids = read_tokens(in);
  const acttok::fast_hf& tok = fitted_fast_hf();
  exercise_codec(tok.codec(), ids, "hf_bpe", /*exact=*/false);
  exercise_decode(tok, std::span<const acttok::token_id>(ids), opt, "fast_hf");
  return 0;
}
