// SPDX-License-Identifier: Apache-2.0
// FAST in Hugging Face compatible mode end to end: float chunks → the reference's integer coefficients, and
// import/export of Hugging Face directories through the tokenizer.
#include <doctest/doctest.h>

#include "../support/data.hpp"
#include "../support/files.hpp"
#include "acttok/data/synthetic.hpp"
#include "acttok/hf.hpp"

#include <cmath>
#include <fstream>

using acttok::matrix_d;
using acttok::matrix_f;

namespace {
// True when γ·c lies within `tol` of a .5 boundary: there a different DCT algorithm (scipy's FFT) may round the
// other way, so bit equality is not defined by the formula (fast-reference.md, "Rounding").
template <class S>
bool near_tie(S scaled, double tol) {
  const double f = std::abs(static_cast<double>(scaled)) - std::floor(std::abs(static_cast<double>(scaled)));
  return std::abs(f - 0.5) < tol;
}
}  // namespace

TEST_CASE("dct2 + scale_round reproduce the reference's integer coefficients for float32 and float64 chunks") {
  std::ifstream in(acttok::test::fixture("fast_float_chunks.json"));
  REQUIRE(in.good());
  const auto fixture = acttok::json::parse(in);
  std::size_t values = 0, equal = 0, near_ties = 0;
  for (const auto& c : fixture.at("cases")) {
    const auto h = c.at("h").get<acttok::index>(), d = c.at("d").get<acttok::index>();
    const auto x = c.at("x").get<std::vector<double>>();
    const auto want = c.at("symbols").get<std::vector<std::int64_t>>();
    const acttok::scale_round q(c.at("scale").get<double>(), acttok::out_of_range::unchecked);
    const acttok::dct2 t;
    const matrix_d xd = Eigen::Map<const matrix_d>(x.data(), h, d);
    const bool is_float = c.at("dtype") == "float32";
    const acttok::matrix_i got = is_float ? q.quantize(t.forward(matrix_f(xd.cast<float>()))) : q.quantize(t.forward(xd));
    const matrix_d coeff = t.forward(xd);
    for (acttok::index i = 0; i < got.size(); ++i) {
      ++values;
      if (got.data()[i] == want[static_cast<std::size_t>(i)]) {
        ++equal;
        continue;
      }
      // Any difference must be a rounding boundary, and off by one.
      CHECK(near_tie(coeff.data()[i] * q.scale(), is_float ? 1e-3 : 1e-9));
      CHECK(std::abs(got.data()[i] - want[static_cast<std::size_t>(i)]) == 1);
      ++near_ties;
    }
  }
  MESSAGE(equal, " of ", values, " coefficients equal; ", near_ties, " differ at a rounding boundary");
  CHECK(values > 20000);
  CHECK(near_ties * 1000 <= values);  // boundary cases are rare
}

TEST_CASE("import_hf loads a Hugging Face directory; export_hf writes one that imports identically") {
  const auto tok = acttok::import_hf(acttok::test::fixture("hf_acttok_small"));
  REQUIRE(tok.fitted());
  const acttok::test::scratch_dir scratch("fast_hf_test");
  const auto dir = scratch / "hf";
  acttok::export_hf(tok, dir);
  const auto back = acttok::import_hf(dir);
  CHECK(back.to_json().dump() == tok.to_json().dump());
  for (const char* f : {"tokenizer.json", "processor_config.json", "tokenizer_config.json"})
    CHECK(std::filesystem::exists(dir / f));
}

TEST_CASE("make_fast_hf fits like the reference fit() and round-trips chunks through its Hugging Face files") {
  acttok::synthetic_options so;
  so.episodes = 6;
  acttok::dataset<double> data = acttok::generate_synthetic(so).episodes;
  // The reference expects normalized actions; scale the synthetic data into roughly [-1, 1].
  for (auto& ep : data) ep = (ep.array() * 0.5).matrix();
  auto tok = acttok::make_fast_hf({.horizon = 10, .vocab_size = 600});
  tok.fit(data);
  const acttok::test::scratch_dir scratch("fast_hf_fit_test");
  const auto dir = scratch / "hf";
  acttok::export_hf(tok, dir);
  const auto back = acttok::import_hf(dir);
  CHECK(back.dims() == tok.dims());
  for (const auto& c : tok.chunk(data[2])) {
    const auto code = tok.encode(c);
    CHECK(back.encode(c) == code);
    CHECK(back.encode(matrix_f(c.cast<float>())).size() > 0);
    const matrix_d decoded = back.decode(code, {.horizon = 10});
    // FAST is lossy by rounding only: |error| <= 0.5/γ per coefficient, orthonormal → per sample <= 0.05·sqrt(H).
    CHECK((decoded - c).cwiseAbs().maxCoeff() <= 0.05 * std::sqrt(10.0) + 1e-9);
  }
}
