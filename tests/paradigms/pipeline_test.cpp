// SPDX-License-Identifier: Apache-2.0
// End to end through the tokenizer: binning (OpenVLA), residual VQ, Fourier flow matching, B-splines (BEAST),
// on the shared Push-T actions (skipped when absent) and on synthetic smooth trajectories.
#include <doctest/doctest.h>

#include "../support/data.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/codec/direct.hpp"
#include "acttok/codec/passthrough.hpp"
#include "acttok/codec/residual_vq.hpp"
#include "acttok/io/csv.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/paradigms.hpp"
#include "acttok/quantize/identity.hpp"
#include "acttok/quantize/standardize.hpp"
#include "acttok/quantize/uniform_bins.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/bspline.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/identity.hpp"

#include <cmath>
#include <optional>
#include <random>
#include <string>

namespace at = acttok;
using at::matrix_d;
using idx = at::index;

namespace {
/// A shared dataset's episodes, or nullopt when absent.
std::optional<at::dataset<double>> load_actions(const std::string& name) {
  const auto path = at::test::shared_dataset(name);
  if (!path) return std::nullopt;
  return at::read_csv(*path).episodes;
}

/// Smooth synthetic episodes (sums of slow sines), D = 3.
at::dataset<double> smooth_episodes(int episodes, int steps, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  at::dataset<double> data;
  for (int e = 0; e < episodes; ++e) {
    matrix_d ep(steps, 3);
    for (int d = 0; d < 3; ++d) {
      const double f = 0.5 + 2.0 * u(rng);
      const double p = 6.28 * u(rng);
      for (int t = 0; t < steps; ++t) ep(t, d) = (d + 1.0) * std::sin(f * t / steps * 6.28 + p) + 0.1 * d;
    }
    data.push_back(ep);
  }
  return data;
}

/// Raw-space range per dimension, for errors relative to the data's scale.
double max_range(const at::dataset<double>& data) {
  const idx d = data[0].cols();
  double out = 0.0;
  for (idx c = 0; c < d; ++c) {
    double lo = data[0](0, c);
    double hi = lo;
    for (const auto& ep : data) {
      lo = std::min(lo, ep.col(c).minCoeff());
      hi = std::max(hi, ep.col(c).maxCoeff());
    }
    out = std::max(out, hi - lo);
  }
  return out;
}

template <class Tok>
Tok reloaded(const Tok& t) {
  return Tok::from_json(at::json::parse(t.to_json().dump()));
}
}  // namespace

TEST_CASE("binning (OpenVLA): one step, ids from the end of a Llama-2 vocabulary, bounded error, strict decode" *
          at::test::needs_shared_data) {
  const auto real = load_actions("pusht");
  if (!real) at::test::skip_missing_dataset("pusht");  // the case then runs on synthetic episodes
  const auto data = real ? *real : smooth_episodes(20, 80, 1);
  // OpenVLA's BOUNDS_Q99 normalization clips, so every normalized value has a bin.
  at::binning tok(at::quantile_normalizer({.clip = true}), at::fixed_chunker(1, 1), at::identity_transform{},
                at::uniform_bins{}, at::direct::openvla(32000));
  tok.fit(data);
  CHECK(tok.vocab_size() == 32000);
  const idx d = data[0].cols();
  const at::matrix_d steps = data[3].topRows(40);
  double worst = 0.0;  // normalized-space error, only for steps inside the quantile range (no clipping)
  int inside = 0;
  for (idx t = 0; t < steps.rows(); ++t) {
    const matrix_d step = steps.row(t);
    const auto code = tok.encode(step);
    REQUIRE(code.size() == static_cast<std::size_t>(d));
    for (const auto id : code) CHECK((id >= 31744 && id <= 31999));
    const matrix_d n_in = tok.normalizer().normalize(step);
    const matrix_d n_out = tok.normalizer().normalize(tok.decode(code));
    if (n_in.cwiseAbs().maxCoeff() < 1.0) {
      worst = std::max(worst, (n_in - n_out).cwiseAbs().maxCoeff());
      ++inside;
    }
  }
  CHECK(inside >= 20);
  // Bin width is 2/255; the value is the center, except the top edge bin. Half a width, plus rounding.
  CHECK(worst <= 1.0 / 255.0 + 1e-9);
  // Model output with an id outside the action range: strict decode names it; reference mode clips like OpenVLA.
  const std::vector<at::token_id> bad{31900, 17};
  const auto r = tok.try_decode(bad);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason().find("token 17 at position 1 is outside the action range [31744, 31999]") != std::string::npos);
  at::decode_options ref;
  ref.mode = at::decode_mode::reference;
  const matrix_d clipped = tok.decode(bad, ref);
  const matrix_d top = tok.decode(std::vector<at::token_id>{31900, 31744}, ref);  // 17 clips to symbol 256 → id 31744
  CHECK(clipped == top);
  const at::binning back = reloaded(tok);
  const matrix_d step = data[5].topRows(1);
  CHECK(back.encode(step) == tok.encode(step));
}

TEST_CASE("vq: residual VQ over flattened chunks; error falls with layers on real chunks; save/load" *
          at::test::needs_shared_data) {
  const auto real = load_actions("pusht");
  if (!real) at::test::skip_missing_dataset("pusht");  // the case then runs on synthetic episodes
  const auto data = real ? *real : smooth_episodes(40, 100, 2);
  at::residual_vq::options o;
  o.layers = 4;
  o.codes = 64;
  o.iterations = 20;
  at::vq tok(at::quantile_normalizer{}, at::fixed_chunker(8, 4), at::identity_transform{}, at::identity_quantizer{},
           at::residual_vq(o));
  tok.fit(data);
  const auto& mse = tok.codec().layer_mse();
  REQUIRE(mse.size() == 4);
  for (std::size_t l = 1; l < 4; ++l) CHECK(mse[l] < mse[l - 1]);
  MESSAGE("vq normalized MSE per layer: ", mse[0], " ", mse[1], " ", mse[2], " ", mse[3]);
  const auto chunks = tok.chunk(data[7]);
  REQUIRE_FALSE(chunks.empty());
  const auto code = tok.encode(chunks[0]);
  CHECK(code.size() == 4);
  const matrix_d back = tok.decode(code);
  CHECK(back.rows() == 8);
  CHECK(back.cols() == data[0].cols());
  const auto r = tok.try_decode(std::vector<at::token_id>{code[0], code[1]});
  CHECK(r.reason().find("got 2 tokens but the code has one per layer, 4") != std::string::npos);
  const at::vq loaded = reloaded(tok);
  CHECK(loaded.encode(chunks[0]) == code);
  CHECK(loaded.decode(code) == back);
}

TEST_CASE("fourier_flow: K standardized DCT coefficients per dimension, rendered at any rate") {
  const auto data = smooth_episodes(30, 120, 3);
  at::fourier_flow tok(at::quantile_normalizer{}, at::fixed_chunker(16, 8), at::dct2(6, 16), at::standardize{},
                at::passthrough{});
  tok.fit(data);
  REQUIRE(tok.quantizer().fitted());
  CHECK(tok.quantizer().mean().rows() == 6);
  const auto chunks = tok.chunk(data[4]);
  const auto code = tok.encode(chunks[1]);
  REQUIRE(code.size() == 18);  // K·D
  at::decode_options at16;
  at16.render_length = 16;
  const matrix_d back = tok.decode(code, at16);
  // Smooth sines over 16 steps keep almost all energy in 6 coefficients.
  CHECK((back - chunks[1]).cwiseAbs().maxCoeff() < 0.05 * max_range(data));
  at::decode_options at32;
  at32.render_length = 31;  // the same curve sampled at about twice the rate: endpoints agree
  const matrix_d dense = tok.decode(code, at32);
  CHECK(dense.rows() == 31);
  CHECK((dense.row(0) - back.row(0)).cwiseAbs().maxCoeff() < 0.05 * max_range(data));
  std::vector<double> bad = code;
  bad[5] = std::nan("");
  CHECK(tok.try_decode(bad, at16).reason().find("value nan at position 5 is not finite") != std::string::npos);
  const at::fourier_flow loaded = reloaded(tok);
  CHECK(loaded.encode(chunks[1]) == code);
}

TEST_CASE("bspline (BEAST): N·D tokens per chunk, bins fitted on the control points, any output length" *
          at::test::needs_shared_data) {
  const auto real = load_actions("pusht");
  if (!real) at::test::skip_missing_dataset("pusht");  // the case then runs on synthetic episodes
  const auto data = real ? *real : smooth_episodes(30, 120, 4);
  at::uniform_bins::options bins;
  bins.conv = at::uniform_bins::convention::plain;
  bins.bins = 256;
  bins.fit_range = true;
  at::bspline_tokenizer tok(at::quantile_normalizer{}, at::fixed_chunker(20, 10), at::bspline(at::bspline::options{4, 10, 0.0}),
              at::uniform_bins(bins), at::direct{});
  tok.fit(data);
  CHECK(tok.vocab_size() == 256);
  const idx d = data[0].cols();
  double sq = 0.0;
  double range_sq = 0.0;
  idx count = 0;
  for (int e = 0; e < 10; ++e) {
    for (const auto& c : tok.chunk(data[static_cast<std::size_t>(e)])) {
      const auto code = tok.encode(c);
      REQUIRE(code.size() == static_cast<std::size_t>(10 * d));
      at::decode_options o;
      o.render_length = 20;
      const matrix_d back = tok.decode(code, o);
      sq += (back - c).squaredNorm();
      count += c.size();
    }
  }
  range_sq = max_range(data) * max_range(data);
  const double rel_rmse = std::sqrt(sq / static_cast<double>(count) / range_sq);
  MESSAGE("bspline tokenizer: RMSE / data range = ", rel_rmse);
  CHECK(rel_rmse < 0.05);
  // A chunk rendered at 40 steps: same end points (clamped spline), twice the samples.
  const auto c0 = tok.chunk(data[2])[0];
  const auto code = tok.encode(c0);
  at::decode_options o40;
  o40.render_length = 40;
  at::decode_options o20;
  o20.render_length = 20;
  const matrix_d dense = tok.decode(code, o40);
  const matrix_d normal = tok.decode(code, o20);
  CHECK(dense.rows() == 40);
  CHECK((dense.row(0) - normal.row(0)).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((dense.row(39) - normal.row(19)).cwiseAbs().maxCoeff() < 1e-9);
  auto bad = code;
  bad[3] = 256;
  CHECK(tok.try_decode(bad, o20).reason().find("token 256 at position 3 is outside the action range [0, 255]") !=
        std::string::npos);
  const at::bspline_tokenizer loaded = reloaded(tok);
  CHECK(loaded.encode(c0) == code);
  CHECK(loaded.decode(code, o20) == normal);
}
