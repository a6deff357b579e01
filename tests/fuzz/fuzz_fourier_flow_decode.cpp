// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: continuous decode (Fourier flow-matching coefficients through passthrough) on arbitrary
// reals: NaN, infinities, subnormals, huge values, wrong counts.
// Input: one decode-options byte, then 8-byte doubles (raw bits), or with the first byte's bit 7 set, small
// fixed-point values (one byte each, in [-4, 4)).
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const bool small = (size > 0 && (data[0] & 0x80U) != 0);
  const acttok::decode_options opt = read_options(in);
  std::vector<double> code;
  while (!in.empty() && code.size() < 4096)
    code.push_back(small ? (static_cast<double>(in.u8()) - 128.0) / 32.0 : in.f64());
  const acttok::fourier_flow& tok = fitted_fourier_flow();
  const auto r = tok.codec().try_decode(code);
  if (r) require(r.value() == code, "passthrough", "decode changed the values");
  exercise_decode(tok, std::span<const double>(code), opt, "fourier_flow");
  return 0;
}
