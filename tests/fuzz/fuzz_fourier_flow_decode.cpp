// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: continuous decode (Fourier flow-matching coefficients through passthrough) on arbitrary
// reals: NaN, infinities, subnormals, huge values, wrong counts.
// Input: one decode-options byte, then 8-byte doubles (raw bits), or with the first byte's bit 7 set, small
// fixed-point values (one byte each, in [-4, 4)) where 0xFF repeats the last value 64·c times (c: the next 2 bytes),
// making codes of millions of values.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const bool small = (size > 0 && (data[0] & 0x80U) != 0);
  const acttok::decode_options opt = read_options(in);
  std::vector<double> code;
  while (!in.empty() && code.size() < fuzz_max_code) {
    if (!small) {
      code.push_back(in.f64());
      continue;
    }
    const std::uint8_t b = in.u8();
    if (b == 0xFF) {
      const std::size_t count = std::size_t{in.u16()} * 64;
      code.insert(code.end(), std::min(count, fuzz_max_code - code.size()), code.empty() ? 0.0 : code.back());
    } else {
      code.push_back((static_cast<double>(b) - 128.0) / 32.0);
    }
  }
  const acttok::fourier_flow& tok = fitted_fourier_flow();
  const auto r = tok.codec().try_decode(std::span<const double>(code).first(std::min(code.size(), fuzz_max_codec_code)));
  if (r) require(std::equal(r.value().begin(), r.value().end(), code.begin()), "passthrough", "decode changed the values");
  exercise_decode(tok, std::span<const double>(code), opt, "fourier_flow");
  return 0;
}
