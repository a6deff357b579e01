// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: decoding model logits (argmax and the logit-weighted expectation) from arbitrary logits,
// widths, bin values and temperatures, including NaN, infinities and subnormals.
// Input: rows (byte % 9), columns (byte: 0 → the fitted bins' width, else byte % 300), a byte choosing the
// temperature, a byte choosing the bin values and the precision, then the logits (raw float/double bits, or with
// bit 7 of that byte set, bytes scaled to [-16, 16)), then raw bin values if asked for.
#include <algorithm>
#include <limits>

#include "acttok/codec/logits.hpp"
#include "fuzz_support.hpp"

namespace {

double pick_temperature(acttok::fuzz::byte_reader& in) {
  constexpr double table[] = {1.0,
                              0.5,
                              2.0,
                              1e-3,
                              1e3,
                              0.0,
                              -1.0,
                              std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::infinity(),
                              1e-300,
                              1e300,
                              5e-324,
                              -std::numeric_limits<double>::infinity(),
                              -0.0};
  const std::uint8_t b = in.u8();
  if (b < std::size(table)) return table[b];
  if (b == 255) return in.f64();
  return static_cast<double>(b) / 64.0;
}

template <class S>
void run(acttok::fuzz::byte_reader& in, acttok::index rows, acttok::index cols, bool small_logits,
         std::span<const double> values, double temperature) {
  using namespace acttok::fuzz;
  acttok::matrix<S> logits(rows, cols);
  bool finite = true;
  for (acttok::index r = 0; r < rows; ++r)
    for (acttok::index c = 0; c < cols; ++c) {
      S v{};
      if (small_logits) {
        v = static_cast<S>((static_cast<double>(in.u8()) - 128.0) / 8.0);
      } else if constexpr (std::same_as<S, float>) {
        const std::uint32_t bits = in.u32();
        std::memcpy(&v, &bits, sizeof v);
      } else {
        v = in.f64();
      }
      logits(r, c) = v;
      finite = finite && std::isfinite(v);
    }

  // Argmax: an error exactly for no column or a non-finite logit; else a column in range holding a maximum.
  const bool argmax_ok = cols > 0 && finite;
  try {
    const std::vector<acttok::index> best = acttok::logit_argmax(logits);
    require(argmax_ok, "logit_argmax", "accepted logits it should refuse");
    require(static_cast<acttok::index>(best.size()) == rows, "logit_argmax", "wrong count");
    for (acttok::index r = 0; r < rows; ++r) {
      const acttok::index b = best[static_cast<std::size_t>(r)];
      require(b >= 0 && b < cols && logits(r, b) == logits.row(r).maxCoeff(), "logit_argmax", "not a maximum");
    }
  } catch (const acttok::invalid_input& e) {
    require(!argmax_ok, "logit_argmax", std::string("refused valid logits: ") + e.what());
  }

  // Expectation: an error exactly for a bad temperature, a width mismatch, or a non-finite logit or value; else a
  // finite convex combination of the bin values.
  bool values_finite = true;
  for (const double v : values) values_finite = values_finite && std::isfinite(v);
  const bool lwe_ok = temperature > 0.0 && std::isfinite(temperature) &&
                      static_cast<acttok::index>(values.size()) == cols && cols > 0 && finite && values_finite;
  try {
    const std::vector<double> out = acttok::logit_expectation(logits, values, temperature);
    require(lwe_ok, "logit_expectation", "accepted input it should refuse");
    require(static_cast<acttok::index>(out.size()) == rows, "logit_expectation", "wrong count");
    const double lo = *std::min_element(values.begin(), values.end());
    const double hi = *std::max_element(values.begin(), values.end());
    const double slack = 1e-12 * std::max(std::abs(lo), std::abs(hi));
    for (const double v : out)
      require(std::isfinite(v) && v >= lo - slack && v <= hi + slack, "logit_expectation",
              "result " + std::to_string(v) + " is not a finite value within the bin values [" + std::to_string(lo) +
                  ", " + std::to_string(hi) + "]");
  } catch (const acttok::invalid_input& e) {
    require(!lwe_ok, "logit_expectation", std::string("refused valid input: ") + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  static const std::vector<double> bins = acttok::bin_values(fitted_binning().quantizer());
  static const std::vector<double> openvla_ids =
      acttok::bin_values(fitted_binning_openvla().quantizer(), fitted_binning_openvla().codec());
  const acttok::index rows = in.u8() % 9;
  const std::uint8_t width = in.u8();
  const double temperature = pick_temperature(in);
  const std::uint8_t how = in.u8();
  const acttok::index cols =
      width == 0 ? static_cast<acttok::index>((how & 1U) != 0 ? openvla_ids.size() : bins.size()) : width % 300;
  const bool small_logits = (how & 0x80U) != 0;
  const bool in_double = (how & 0x40U) != 0;
  // Bin values: the fitted bins (symbol order), OpenVLA's id order, or raw doubles read after the logits.
  const unsigned source = (how >> 1) & 3U;
  std::vector<double> values = source == 1 ? openvla_ids : bins;
  byte_reader logits_in = in;
  if (source >= 2) {
    // Raw values come after the logits: skip past them first so both parts are read from fixed places.
    const std::size_t logit_bytes = static_cast<std::size_t>(rows * cols) * (small_logits ? 1U : in_double ? 8U : 4U);
    byte_reader values_in = in;
    for (std::size_t i = 0; i < logit_bytes; ++i) (void)values_in.u8();
    values.assign(static_cast<std::size_t>(cols), 0.0);
    for (double& v : values) v = source == 2 ? (static_cast<double>(values_in.u8()) - 128.0) / 16.0 : values_in.f64();
  }
  if (in_double) {
    run<double>(logits_in, rows, cols, small_logits, values, temperature);
  } else {
    run<float>(logits_in, rows, cols, small_logits, values, temperature);
  }
  return 0;
}
