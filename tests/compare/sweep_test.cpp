// SPDX-License-Identifier: Apache-2.0
// acttok: tests of comparison sweeps — the spec parser, the grid, a sweep point against a plain comparison, the
// token-length statistics and budget, the Pareto front and the trade-off figure.
#include <acttok/compare/json.hpp>
#include <acttok/compare/pareto.hpp>
#include <acttok/compare/sweep.hpp>
#include <acttok/data/synthetic.hpp>
#include <acttok/report/tradeoff.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using acttok::json;

acttok::labeled_dataset small_data() {
  acttok::synthetic_options o;
  o.episodes = 6;
  o.min_length = 40;
  o.max_length = 60;
  return acttok::generate_synthetic(o);
}

acttok::comparison_settings quick(std::vector<std::string> paradigms) {
  acttok::comparison_settings s;
  s.paradigms = std::move(paradigms);
  s.horizon = 8;
  s.holdout = 0.34;
  s.min_time = 0;
  s.threads = 2;
  return s;
}

/// A report as JSON without what depends on the clock.
json untimed(json p) {
  for (const char* k : {"encode_chunks_per_s", "decode_chunks_per_s", "fit_seconds", "pareto"}) p.erase(k);
  return p;
}

std::size_t count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + needle.size())) ++n;
  return n;
}

}  // namespace

TEST_CASE("parse_sweep_axis reads numbers as JSON and other text as names") {
  const auto a = acttok::parse_sweep_axis("vocab_size=256,512,1024");
  CHECK(a.option == "vocab_size");
  REQUIRE(a.values.size() == 3);
  CHECK(a.values[0].is_number_integer());
  CHECK(a.values[2] == 1024);
  const auto b = acttok::parse_sweep_axis("scale=5,12.5");
  CHECK(b.values[1].is_number_float());
  CHECK(b.values[1] == 12.5);
  const auto c = acttok::parse_sweep_axis("symbols=error,saturate");
  CHECK(c.values[1] == "saturate");

  using acttok::invalid_input;
  CHECK_THROWS_WITH_AS((void)acttok::parse_sweep_axis("vocab_size"),
                       "compare --sweep: 'vocab_size' is not of the form option=value,value,...", invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::parse_sweep_axis("=1,2"), "compare --sweep: '=1,2' names no option before '='",
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::parse_sweep_axis("bins=16,,32"),
                       doctest::Contains("bins has an empty value in 'bins=16,,32'"), invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::parse_sweep_axis("bins="), doctest::Contains("bins has an empty value"),
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::parse_sweep_axis("codes=16,32,16"), "compare --sweep: codes lists 16 twice",
                       invalid_input);
}

TEST_CASE("sweep_points: each paradigm over the axes it has, the last axis fastest") {
  using acttok::detail::sweep_points;
  const std::vector<acttok::sweep_axis> axes{acttok::parse_sweep_axis("horizon=4,8"),
                                             acttok::parse_sweep_axis("codes=16,32,64")};
  const auto points = sweep_points<acttok::builtin_paradigms>({"fast", "vq"}, axes);
  REQUIRE(points.size() == 2 + 6);  // fast has horizon only; vq has both
  CHECK(points[0].paradigm == "fast");
  CHECK(points[0].setting == json{{"horizon", 4}});
  CHECK(points[1].setting == json{{"horizon", 8}});
  CHECK(points[2].paradigm == "vq");
  CHECK(points[2].setting == json{{"horizon", 4}, {"codes", 16}});
  CHECK(points[3].setting == json{{"horizon", 4}, {"codes", 32}});
  CHECK(points[7].setting == json{{"horizon", 8}, {"codes", 64}});
  // A paradigm with none of the swept options is measured once, with no setting.
  const auto once = sweep_points<acttok::builtin_paradigms>({"fast", "vq"}, {acttok::parse_sweep_axis("codes=8,16")});
  REQUIRE(once.size() == 3);
  CHECK(once[0].paradigm == "fast");
  CHECK(once[0].setting.empty());
}

TEST_CASE("sweep_points refuses bad sweeps with what, where and the value") {
  using acttok::invalid_input;
  using acttok::parse_sweep_axis;
  const auto points = [](std::vector<std::string> paradigms, std::vector<acttok::sweep_axis> axes) {
    return acttok::detail::sweep_points<acttok::builtin_paradigms>(paradigms, axes);
  };
  CHECK_THROWS_WITH_AS(points({"fast"}, {parse_sweep_axis("vocab_sz=1,2")}),
                       doctest::Contains("compare --sweep: unknown option 'vocab_sz'; the options of fast are "
                                         "horizon, stride, scale, vocab_size"),
                       invalid_input);
  CHECK_THROWS_WITH_AS(points({"fast", "binning"}, {parse_sweep_axis("codes=16")}),
                       "compare --sweep: 'codes' is not an option of fast, binning; it is one of vq", invalid_input);
  CHECK_THROWS_WITH_AS(points({"vq"}, {parse_sweep_axis("codes=16,0")}),
                       "compare --sweep: vq codes=0 is refused: residual_vq::residual_vq: codes 0 is outside "
                       "[1, 16777216]",
                       invalid_input);
  CHECK_THROWS_WITH_AS(points({"binning"}, {parse_sweep_axis("bins=2.5")}),
                       "compare --sweep: binning bins=2.5 is refused: any_tokenizer::make: option 'bins' is 2.5, "
                       "expected an integer",
                       invalid_input);
  CHECK_THROWS_WITH_AS(points({"vq"}, {parse_sweep_axis("codes=16"), parse_sweep_axis("codes=32")}),
                       "compare --sweep: codes is swept twice", invalid_input);
}

TEST_CASE("a sweep point measures exactly what a comparison with that setting measures") {
  const auto data = small_data();
  auto s = quick({"fast", "binning"});
  s.token_budget = 12;
  const acttok::comparison swept =
      acttok::compare_sweep(data, s, {acttok::parse_sweep_axis("vocab_size=300,600")}, "synthetic");
  REQUIRE(swept.paradigms.size() == 3);  // fast twice, binning (no vocab_size option) once
  CHECK(acttok::display_name(swept.paradigms[0]) == "fast vocab_size=300");
  CHECK(acttok::display_name(swept.paradigms[2]) == "binning");

  auto plain_settings = quick({"fast"});
  plain_settings.token_budget = 12;
  plain_settings.vocab_size = 600;
  const acttok::comparison plain = acttok::compare(data, plain_settings, "synthetic");
  const json a = acttok::to_json(swept), b = acttok::to_json(plain);
  json point = untimed(a["paradigms"][1]);
  CHECK(point["setting"] == json{{"vocab_size", 600}});
  CHECK(point["label"] == "fast vocab_size=600");
  point.erase("setting");
  point.erase("label");
  CHECK(point == untimed(b["paradigms"][0]));
  CHECK(a["sweep"] == json::array({{{"option", "vocab_size"}, {"values", {300, 600}}}}));
  CHECK_FALSE(b.contains("sweep"));

  // The larger vocabulary's first merges are the smaller one's (training is greedy and deterministic) and its
  // extra merges only shorten codes, so its chunks are never longer.
  CHECK(a["paradigms"][1]["tokens_per_chunk_mean"].get<double>() <=
        a["paradigms"][0]["tokens_per_chunk_mean"].get<double>());
}

TEST_CASE("token-length percentiles, budget share and tokens per second follow the per-chunk lengths") {
  const auto data = small_data();
  auto s = quick({"fast"});
  s.token_budget = 10;
  s.rate_hz = 20.0;
  const acttok::comparison c = acttok::compare(data, s, "synthetic");
  const acttok::paradigm_report& r = c.paradigms.front();
  std::vector<double> sorted = acttok::detail::encoded_lengths(r);
  REQUIRE(sorted.size() > 3);
  std::sort(sorted.begin(), sorted.end());
  std::size_t over = 0;
  double tokens = 0, steps = 0;
  for (std::size_t i = 0; i < r.tokens.size(); ++i) {
    over += r.tokens[i] > 10 ? 1U : 0U;
    tokens += r.tokens[i];
    steps += r.real_steps[i];
  }
  const json p = acttok::to_json(c)["paradigms"][0];
  CHECK(p["tokens_per_chunk_max"].get<double>() == sorted.back());
  CHECK(p["tokens_per_chunk_p50"].get<double>() >= sorted.front());
  CHECK(p["tokens_per_chunk_p50"].get<double>() <= p["tokens_per_chunk_p90"].get<double>());
  CHECK(p["tokens_per_chunk_p90"].get<double>() <= p["tokens_per_chunk_p99"].get<double>());
  CHECK(p["tokens_per_chunk_p99"].get<double>() <= sorted.back());
  CHECK(p["chunks_over_token_budget"] == over);
  CHECK(p["share_over_token_budget"].get<double>() == doctest::Approx(static_cast<double>(over) / static_cast<double>(sorted.size())));
  CHECK(p["tokens_per_second"].get<double>() == doctest::Approx(20.0 * tokens / steps));
  CHECK(p["tokens_per_step"].get<double>() == doctest::Approx(tokens / steps));
  CHECK(steps < static_cast<double>(r.tokens.size() * 8));  // the episodes' last chunks are padded
}

TEST_CASE("percentile_of interpolates like numpy") {
  using acttok::detail::percentile_of;
  CHECK(percentile_of({4, 1, 3, 2}, 50) == doctest::Approx(2.5));
  CHECK(percentile_of({4, 1, 3, 2}, 90) == doctest::Approx(3.7));
  CHECK(percentile_of({7}, 99) == 7);
  CHECK(std::isnan(percentile_of({}, 50)));
}

TEST_CASE("pareto_front keeps the points no other point beats in both costs") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  //                       a    b    c    d    e    f
  const std::vector<double> x{1.0, 2.0, 3.0, 2.0, 4.0, nan};
  const std::vector<double> y{5.0, 3.0, 1.0, 4.0, 1.0, 0.0};
  const auto f = acttok::pareto_front(x, y);
  CHECK(f == std::vector<bool>{true, true, true, false, false, false});  // d beaten by b, e by c; f is not measured
  CHECK(acttok::pareto_front({1, 1}, {2, 2}) == std::vector<bool>{true, true});  // ties are both kept
}

TEST_CASE("tradeoff_chart rings the front and labels every point") {
  const std::vector<acttok::report::tradeoff_point> pts{
      {"fast", "256", 10, 0.02, true}, {"fast", "512", 8, 0.02, true}, {"vq", "16", 4, 0.09, true},
      {"vq", "32", 5, 0.10, false},    {"vq", "64", std::nan(""), 0.1, false}};
  const std::string svg = acttok::report::tradeoff_chart({"t", "s", "tokens per step", "MAE"}, pts).str();
  CHECK(count(svg, "fill=\"none\" stroke=\"#222222\" stroke-width=\"1.4\"") == 3);  // the rings
  CHECK(count(svg, ">256</text>") == 1);
  CHECK(count(svg, ">64</text>") == 0);  // not finite: not drawn
  CHECK(count(svg, "stroke-dasharray=\"5 3\"") == 2);  // the staircase and its legend swatch
  CHECK_THROWS_WITH_AS((void)acttok::report::tradeoff_chart({}, {{"a", "", std::nan(""), 1, false}}),
                       "report::tradeoff_chart: no point has finite coordinates", acttok::invalid_input);
}

TEST_CASE("held-out episodes are measured on the tokenizer's tiles: each chunk decided at its own start") {
  const auto data = small_data();
  auto s = quick({"fast", "stable-fast", "token-targeted"});
  s.stride = 3;  // training windows every 3 steps: most tiles start between two of them
  const acttok::comparison c = acttok::compare(data, s, "synthetic");
  REQUIRE(c.paradigms.size() == 3);
  acttok::comparison scratch;
  acttok::detail::comparison_context ctx;
  auto settings = s;
  acttok::detail::prepare_comparison<acttok::builtin_paradigms>(data, settings, "synthetic", scratch, ctx);
  for (const auto& r : c.paradigms) {
    CAPTURE(r.name);
    auto tok = acttok::any_tokenizer::make_with<acttok::builtin_paradigms>(
        r.name, acttok::detail::comparison_options(settings, 3, ctx, json::object()));
    tok.fit(ctx.train, acttok::fit_options{s.threads});
    std::vector<double> lengths;
    bool between = false;
    for (const std::size_t e : ctx.eval)
      for (const acttok::window w : tok.tiles(data.episodes[e])) {
        lengths.push_back(static_cast<double>(w.length));
        between |= w.start % 3 != 0;
      }
    CHECK(r.chunk_lengths == lengths);
    if (r.name == "fast") {
      for (const double l : lengths) CHECK(l == 8.0);  // fixed tiles of H rows, whatever the stride
    } else {
      CHECK(between);
    }
  }
}
