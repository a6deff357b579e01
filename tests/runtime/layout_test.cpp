// SPDX-License-Identifier: Apache-2.0
// The action layout: validation, JSON, openpi / lerobot factories, statistics, and laid_out<Tok> over paradigms.
#include "acttok/core/layout.hpp"
#include "acttok/laid_out.hpp"
#include "acttok/paradigms.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <random>

namespace {

using idx = acttok::index;
using acttok::matrix_d;

acttok::dataset<double> padded_dataset(idx real, idx width, double pad_value) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  acttok::dataset<double> out;
  for (int e = 0; e < 5; ++e) {
    matrix_d ep = matrix_d::Constant(30, width, pad_value);
    for (idx r = 0; r < 30; ++r)
      for (idx c = 0; c < real; ++c)
        ep(r, c) = std::sin(0.2 * static_cast<double>(r) + static_cast<double>(c) + e) + 0.01 * g(rng);
    out.push_back(ep);
  }
  return out;
}

}  // namespace

TEST_CASE("openpi layout: real columns first, zero padding to 32, strip and restore") {
  const auto l = acttok::openpi_layout({{"arm", 6}, {"gripper", 1}});
  CHECK(l.width() == 32);
  CHECK(l.real_width() == 7);
  const auto mask = l.padding_mask();
  CHECK_FALSE(mask[6]);
  CHECK(mask[7]);
  CHECK(mask[31]);
  matrix_d full = matrix_d::Constant(3, 32, 9.0);
  full.leftCols(7).setOnes();
  const matrix_d real = l.strip(full);
  CHECK(real.cols() == 7);
  const matrix_d back = l.restore(real);
  CHECK(back.leftCols(7) == full.leftCols(7));
  CHECK(back.rightCols(25).isZero());  // padding is filled, whatever the input held there
  CHECK_THROWS_WITH_AS((void)l.strip(matrix_d::Zero(2, 8)), doctest::Contains("chunk has 8 columns, expected the model width 32"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)l.restore(matrix_d::Zero(2, 8)), doctest::Contains("chunk has 8 columns, expected the real width 7"),
                       acttok::invalid_input);
}

TEST_CASE("aloha layout names lerobot's 14 actions, grouped per arm and gripper") {
  const auto l = acttok::aloha_layout();
  CHECK(l.real_width() == 14);
  CHECK(l.group("left_arm").names.front() == "left_waist");
  CHECK(l.group("right_gripper").dims == std::vector<idx>{13});
  CHECK_THROWS_WITH_AS((void)l.group("torso"), doctest::Contains("no group is called 'torso'"), acttok::invalid_input);
  const auto n = acttok::layout_from_names({"x", "y", "z"}, 8);
  CHECK(n.real_width() == 3);
  CHECK(n.width() == 8);
}

TEST_CASE("layout validation: overlapping groups, out-of-range columns, uncovered columns, width mismatch") {
  using acttok::action_group;
  CHECK_THROWS_WITH_AS(acttok::action_layout(4, {action_group{"a", {0, 1, 2}}, action_group{"b", {2, 3}}}),
                       doctest::Contains("column 2 is in group 'a' and in group 'b' (groups overlap)"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::action_layout(4, {action_group{"a", {0, 1, 2, 4}}}),
                       doctest::Contains("group 'a' has column 4, outside [0, 4)"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::action_layout(4, {action_group{"a", {0, 1, 2}}}),
                       doctest::Contains("column 3 of the width 4 is in no group"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::action_layout(2, {action_group{"p", {0, 1}, true}}),
                       doctest::Contains("every column of the width 2 is padding"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::openpi_layout({{"arm", 40}}), doctest::Contains("take 40 columns, more than the model width 32"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::action_layout(2, {action_group{"a", {0, 1}, false, 0.0, {"x"}}}),
                       doctest::Contains("group 'a' has 1 names for 2 columns"), acttok::invalid_input);
}

TEST_CASE("layout JSON round trip keeps groups, fills and statistics; damaged layouts are format errors") {
  auto l = acttok::action_layout(5, {acttok::action_group{"arm", {0, 2}, false, 0.0, {"j0", "j1"}},
                                     acttok::action_group{"pad", {1, 3, 4}, true, -1.5}});
  acttok::dataset<double> data{matrix_d::Random(20, 5), matrix_d::Random(10, 5)};
  l.fit_stats(data);
  REQUIRE(l.group("arm").stats.has_value());
  CHECK(l.group("arm").stats->count == 30);
  const double mean0 = (data[0].col(0).sum() + data[1].col(0).sum()) / 30.0;
  CHECK(l.group("arm").stats->mean[0] == doctest::Approx(mean0).epsilon(1e-12));
  CHECK(l.group("arm").stats->q01[1] <= l.group("arm").stats->q99[1]);
  const auto back = acttok::action_layout::from_json(l.to_json());
  CHECK(back == l);
  CHECK(back.restore(matrix_d::Zero(1, 2))(0, 3) == -1.5);
  auto j = l.to_json();
  j["groups"][1]["dims"] = std::vector<idx>{1, 2, 4};
  CHECK_THROWS_WITH_AS((void)acttok::action_layout::from_json(j), doctest::Contains("(groups overlap)"),
                       acttok::format_error);
  j = l.to_json();
  j["width"] = 6;
  CHECK_THROWS_WITH_AS((void)acttok::action_layout::from_json(j), doctest::Contains("column 5 of the width 6 is in no group"),
                       acttok::format_error);
}

TEST_CASE_TEMPLATE("laid_out<Tok>: fit and encode see the real columns only, decode restores the model width", Tok,
                   acttok::fast, acttok::fourier_flow, acttok::bspline_tokenizer) {
  Tok inner;
  if constexpr (std::same_as<Tok, acttok::fast>) inner = acttok::make_fast({.horizon = 10, .vocab_size = 300});
  else if constexpr (std::same_as<Tok, acttok::fourier_flow>) inner = acttok::make_fourier_flow({.horizon = 10});
  else inner = acttok::make_bspline({.horizon = 10});
  acttok::laid_out<Tok> tok(inner, acttok::openpi_layout({{"arm", 3}}, 32));
  tok.fit(padded_dataset(3, 32, 0.0));
  CHECK(tok.tokenizer().dims() == 3);
  REQUIRE(tok.layout().group("arm").stats.has_value());
  const auto data = padded_dataset(3, 32, 7.0);  // padding columns hold junk: encode ignores them
  const matrix_d chunk = data[0].topRows(10);
  const auto code = tok.encode(chunk);
  CHECK(code == tok.tokenizer().encode(matrix_d(chunk.leftCols(3))));
  const matrix_d out = tok.decode(code);
  REQUIRE(out.cols() == 32);
  CHECK(out.rightCols(29).isZero());
  CHECK((out.leftCols(3) - chunk.leftCols(3)).cwiseAbs().maxCoeff() < 0.2);

  const auto path = std::filesystem::temp_directory_path() / "acttok_laid_out_test.json";
  tok.save(path);
  const auto loaded = acttok::laid_out<Tok>::load(path);
  CHECK(loaded.layout() == tok.layout());
  CHECK(loaded.encode(chunk) == code);
  std::filesystem::remove(path);

  auto j = tok.to_json();
  j["content"]["layout"] = acttok::openpi_layout({{"arm", 4}}, 32).to_json();
  j["checksum"] = acttok::detail::checksum_text(j["content"].dump());
  CHECK_THROWS_WITH_AS((void)acttok::laid_out<Tok>::from_json(j),
                       doctest::Contains("the layout has 4 real columns but the tokenizer was fitted on D = 3"),
                       acttok::format_error);
  CHECK_THROWS_WITH_AS((void)tok.encode(matrix_d::Zero(10, 3)), doctest::Contains("expected the model width 32"),
                       acttok::invalid_input);
}
