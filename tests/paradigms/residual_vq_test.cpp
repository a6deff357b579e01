// SPDX-License-Identifier: Apache-2.0
// residual_vq: fit (k-means++ and Lloyd per layer), nearest-code search, id conventions, errors, files.
#include <doctest/doctest.h>

#include "acttok/codec/residual_vq.hpp"

#include <limits>
#include <random>
#include <vector>

using idx = acttok::index;
using acttok::matrix_d;
using acttok::residual_vq;
using acttok::token_id;

namespace {
/// N vectors of length dim around 12 cluster centres, plus noise: structure each layer can remove.
std::vector<std::vector<double>> clustered(int n, int dim, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::vector<double>> centres(12, std::vector<double>(static_cast<std::size_t>(dim)));
  for (auto& c : centres)
    for (auto& v : c) v = 3.0 * g(rng);
  std::vector<std::vector<double>> out;
  for (int i = 0; i < n; ++i) {
    auto v = centres[static_cast<std::size_t>(i % 12)];
    for (auto& x : v) x += 0.3 * g(rng);
    out.push_back(v);
  }
  return out;
}

residual_vq::options opts(idx layers, idx codes) {
  residual_vq::options o;
  o.layers = layers;
  o.codes = codes;
  return o;
}

residual_vq fitted(const std::vector<std::vector<double>>& data, residual_vq::options o) {
  residual_vq vq(o);
  vq.fit(data, {});
  return vq;
}
}  // namespace

TEST_CASE("residual_vq: the reconstruction error falls layer by layer and matches encode/decode") {
  const auto data = clustered(600, 14, 1);
  const residual_vq vq = fitted(data, opts(4, 16));
  const auto& mse = vq.layer_mse();
  REQUIRE(mse.size() == 4);
  double variance = 0.0;  // error with no code at all: mean squared deviation from 0 is the baseline
  for (const auto& v : data)
    for (const double x : v) variance += x * x;
  variance /= 600.0 * 14.0;
  CHECK(mse[0] < 0.1 * variance);  // 16 codes capture the 12 clusters
  for (std::size_t l = 1; l < mse.size(); ++l) {
    CAPTURE(l);
    CHECK(mse[l] < mse[l - 1]);  // each layer removes part of the residual noise
  }
  // The recorded error is what encode → decode gives on the training data.
  double err = 0.0;
  for (const auto& v : data) {
    const auto code = vq.encode(v);
    REQUIRE(code.size() == 4);
    const auto back = vq.decode(code);
    for (std::size_t j = 0; j < v.size(); ++j) err += (back[j] - v[j]) * (back[j] - v[j]);
  }
  CHECK(err / (600.0 * 14.0) == doctest::Approx(mse.back()).epsilon(1e-9));
}

TEST_CASE("residual_vq: the same seed gives identical codebooks and JSON; another seed differs") {
  const auto data = clustered(300, 6, 2);
  const auto a = fitted(data, opts(3, 8));
  const auto b = fitted(data, opts(3, 8));
  CHECK(a.to_json().dump() == b.to_json().dump());
  auto o = opts(3, 8);
  o.seed = 99;
  const auto c = fitted(data, o);
  CHECK(c.to_json().dump() != a.to_json().dump());
}

TEST_CASE("residual_vq: nearest-code search (one matrix product) equals brute force") {
  const auto data = clustered(400, 9, 3);
  const residual_vq vq = fitted(data, opts(2, 32));
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 2.0);
  matrix_d x(3000, 9);  // more than one 2048-row block
  for (idx i = 0; i < x.size(); ++i) x.data()[i] = g(rng);
  for (idx layer = 0; layer < 2; ++layer) {
    const auto got = vq.nearest(layer, x);
    const matrix_d& cb = vq.codebook(layer);
    idx mismatches = 0;
    for (idx i = 0; i < x.rows(); ++i) {
      idx best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (idx k = 0; k < cb.rows(); ++k) {
        const double d = (x.row(i) - cb.row(k)).squaredNorm();
        if (d < best_d) {
          best_d = d;
          best = k;
        }
      }
      mismatches += got[static_cast<std::size_t>(i)] != best ? 1 : 0;
    }
    CHECK(mismatches == 0);
  }
  // The batch encoder agrees with the single one.
  const acttok::matrix_i ids = vq.encode_batch(x.topRows(50));
  for (idx i = 0; i < 50; ++i) {
    const std::vector<double> row(x.row(i).data(), x.row(i).data() + 9);
    CHECK(vq.encode(row) == std::vector<token_id>{ids(i, 0), ids(i, 1)});
  }
}

TEST_CASE("residual_vq: id conventions shared / per_layer, offset / from_end (MiniVLA, VQ-VLA)") {
  const auto data = clustered(200, 4, 4);
  auto o = opts(3, 8);
  const auto per_layer = fitted(data, o);  // l·K + c
  o.ids = residual_vq::id_convention::shared;
  const auto shared = fitted(data, o);  // c
  o.map = residual_vq::mapping::from_end;
  o.vocab_size = 32000;
  const auto minivla = fitted(data, o);  // V − 1 − c
  o.ids = residual_vq::id_convention::per_layer;
  const auto vqvla = fitted(data, o);  // V − 1 − (c + K·l)
  CHECK(per_layer.vocab_size() == 24);
  CHECK(shared.vocab_size() == 8);
  CHECK(minivla.vocab_size() == 32000);
  for (const auto& v : data) {
    const auto p = per_layer.encode(v);
    const auto s = shared.encode(v);
    const auto m = minivla.encode(v);
    const auto q = vqvla.encode(v);
    for (std::size_t l = 0; l < 3; ++l) {
      CHECK(s[l] >= 0);
      CHECK(s[l] < 8);
      CHECK(p[l] == static_cast<token_id>(l) * 8 + s[l]);  // same codebooks: fit does not depend on the ids
      CHECK(m[l] == 31999 - s[l]);
      CHECK(q[l] == 31999 - p[l]);
    }
    CHECK(shared.decode(s) == per_layer.decode(p));
    CHECK(minivla.decode(m) == vqvla.decode(q));
  }
  // Decode errors name the id, the position and that position's range.
  CHECK(per_layer.try_decode(std::vector<token_id>{0, 3, 16}).reason() ==
        "residual_vq::decode: token 3 at position 1 is outside layer 1's range [8, 15]");
  CHECK(vqvla.try_decode(std::vector<token_id>{31999, 31990, 31900}).reason() ==
        "residual_vq::decode: token 31900 at position 2 is outside layer 2's range [31976, 31983]");
  CHECK(shared.try_decode(std::vector<token_id>{0, 8, 1}).reason() ==
        "residual_vq::decode: token 8 at position 1 is outside layer 1's range [0, 7]");
  CHECK_THROWS_WITH_AS((void)shared.decode(std::vector<token_id>{0, 1}),
                       doctest::Contains("got 2 tokens but the code has one per layer, 3"), acttok::decode_error);
  // The reference (MiniVLA) decode clips codes into [0, K − 1].
  CHECK(minivla.decode_reference(std::vector<token_id>{40000, 31999, 0}).value() ==
        minivla.decode(std::vector<token_id>{31999, 31999, 31992}));
}

TEST_CASE("residual_vq: fewer vectors than codes and duplicate data fit without failure (duplicate codes)") {
  const std::vector<std::vector<double>> few{{1.0, 2.0}, {1.0, 2.0}, {-3.0, 0.5}};
  const auto vq = fitted(few, opts(2, 8));
  CHECK(vq.layer_mse()[0] == 0.0);  // every vector is a code
  CHECK(vq.layer_mse()[1] == 0.0);
  for (const auto& v : few) CHECK(vq.decode(vq.encode(v)) == v);
}

TEST_CASE("residual_vq: input errors and save/load round trip") {
  residual_vq unfitted(opts(2, 4));
  CHECK_THROWS_WITH_AS((void)unfitted.encode(std::vector<double>{1.0}), doctest::Contains("not fitted"),
                       acttok::invalid_input);
  CHECK(unfitted.try_decode(std::vector<token_id>{0, 4}).reason().find("not fitted") != std::string::npos);
  CHECK_THROWS_WITH_AS(unfitted.fit({{1.0, 2.0}, {1.0}}, {}),
                       doctest::Contains("sequence 1 has 1 values but sequence 0 has 2"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(unfitted.fit({{1.0, std::numeric_limits<double>::quiet_NaN()}}, {}),
                       doctest::Contains("value nan at sequence 0, position 1 is not finite"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(unfitted.fit({}, {}), doctest::Contains("no sequences"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(residual_vq(opts(0, 4)), doctest::Contains("layers 0 is outside [1, 4096]"),
                       acttok::invalid_input);
  auto o = opts(2, 300);
  o.map = residual_vq::mapping::from_end;
  o.vocab_size = 500;
  CHECK_THROWS_WITH_AS(residual_vq{o}, doctest::Contains("vocab_size 500 is outside [600,"), acttok::invalid_input);

  const auto data = clustered(120, 5, 6);
  const auto vq = fitted(data, opts(3, 6));
  CHECK_THROWS_WITH_AS((void)vq.encode(std::vector<double>(6, 0.0)),
                       doctest::Contains("got 6 values but the codebooks were fitted on 5"), acttok::invalid_input);
  const auto loaded = residual_vq::from_json(acttok::json::parse(vq.to_json().dump()));
  CHECK(loaded.to_json() == vq.to_json());
  for (int l = 0; l < 3; ++l) CHECK(loaded.codebook(l) == vq.codebook(l));  // bit-exact doubles
  for (const auto& v : data) {
    const auto code = vq.encode(v);
    CHECK(loaded.encode(v) == code);
    CHECK(loaded.decode(code) == vq.decode(code));
  }
  auto j = vq.to_json();
  j["codebooks"][1].erase(0);
  CHECK_THROWS_WITH_AS((void)residual_vq::from_json(j),
                       doctest::Contains("codebook 1 has 29 values, expected codes·dim = 6·5"), acttok::format_error);
  j = vq.to_json();
  j["ids"] = "mixed";
  CHECK_THROWS_WITH_AS((void)residual_vq::from_json(j), doctest::Contains("field 'ids' is 'mixed'"),
                       acttok::format_error);
  j = vq.to_json();
  j["layers"] = 4;
  CHECK_THROWS_WITH_AS((void)residual_vq::from_json(j), doctest::Contains("has 3 layers"), acttok::format_error);
  CHECK_FALSE(residual_vq::from_json(residual_vq{}.to_json()).fitted());
}
