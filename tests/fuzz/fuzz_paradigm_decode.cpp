// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: decode of every registered paradigm through any_tokenizer, so that a paradigm added to the
// registry is fuzzed without a target of its own.
// Input: a paradigm byte (its index in any_tokenizer::names(), modulo their count), one decode-options byte, then
// token ids in the fuzz_support token format (discrete paradigms) or 8-byte reals (continuous ones).
#include "fuzz_registry.hpp"

// Every paradigm is fitted before the first input, so no input's time limit pays for a fit.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  using namespace acttok::fuzz;
  for (std::size_t i = 0; i < registered_paradigm_count(); ++i) (void)registered_paradigm(i);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const acttok::any_tokenizer& tok = registered_paradigm(in.u8());
  const acttok::decode_options opt = read_options(in);
  acttok::any_code code;
  if (tok.is_discrete()) {
    code = read_tokens(in);
  } else {
    std::vector<double> reals;
    while (!in.empty() && reals.size() < 4096) reals.push_back(in.f64());
    code = std::move(reals);
  }
  const char* who = tok.name().c_str();
  std::optional<acttok::result<acttok::matrix_d>> attempt;
  try {
    attempt.emplace(tok.try_decode(code, opt));
  } catch (const acttok::invalid_input& e) {
    // Only options may be refused by throwing: a render length the transform cannot honour, a horizon, dims or
    // render length beyond the limits, or dims other than the fitted D.
    const bool option = opt.render_length || opt.horizon || (opt.dims && *opt.dims != tok.dims());
    require(option, who, std::string("try_decode threw on valid options: ") + e.what());
    require_reason(e.what(), who);
    return 0;
  }
  const auto& r = *attempt;
  if (r) {
    require_actions(r.value(), tok.dims(), who);
    if (opt.render_length) require(r.value().rows() == *opt.render_length, who, "decode ignored render_length");
  } else {
    require_reason(r.reason(), who);
  }
  try {
    const acttok::matrix_d m = tok.decode(code, opt);
    require(r.has_value(), who, "decode succeeded where try_decode failed");
    require(same_bits(m, r.value()), who, "decode and try_decode differ");
  } catch (const acttok::decode_error& e) {
    require(!r.has_value(), who, "decode threw where try_decode succeeded");
    require(r.reason() == e.what(), who, "decode_error text differs from the try_decode reason");
  }
  return 0;
}
