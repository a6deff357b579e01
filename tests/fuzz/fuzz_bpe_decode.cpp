// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: native BPE decode (FAST) on arbitrary token ids, at the codec and through the tokenizer.
// Input: one decode-options byte, then token ids in the fuzz_support token format.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const acttok::decode_options opt = read_options(in);
  const std::vector<acttok::token_id> ids = read_tokens(in);
  const acttok::fast& tok = fitted_fast();
  exercise_codec(tok.codec(), ids, "bpe");
  exercise_decode(tok, std::span<const acttok::token_id>(ids), opt, "fast");
  return 0;
}
