// SPDX-License-Identifier: Apache-2.0
// acttok: tests of the report helpers the tool draws with (SVG canvas, ticks, charts, tables, progress bar).
#include <acttok/report/charts.hpp>
#include <acttok/report/progress.hpp>
#include <acttok/report/svg.hpp>
#include <acttok/report/table.hpp>

#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::size_t count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + needle.size())) ++n;
  return n;
}

}  // namespace

TEST_CASE("svg_escape and svg_num") {
  CHECK(acttok::report::svg_escape("a<b & \"c\" 'd'>") == "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;");
  CHECK(acttok::report::svg_num(1.0) == "1");
  CHECK(acttok::report::svg_num(2.5) == "2.5");
  CHECK(acttok::report::svg_num(-0.004) == "0");  // never "-0"
  CHECK(acttok::report::svg_num(3.14159) == "3.14");
}

TEST_CASE("nice_ticks covers the range with 1-2-2.5-5 steps") {
  using acttok::report::nice_ticks;
  const auto t = nice_ticks(0.0, 1.0, 5);
  CHECK(t.step == doctest::Approx(0.25));
  REQUIRE(t.values.size() == 5);
  CHECK(t.values.front() == 0.0);
  CHECK(t.values.back() == doctest::Approx(1.0));

  const auto u = nice_ticks(3.2, 47.0, 6);
  CHECK(u.lo <= 3.2);
  CHECK(u.hi >= 47.0);
  CHECK(u.step == doctest::Approx(10.0));
  for (const double v : u.values) CHECK(std::abs(v / u.step - std::round(v / u.step)) < 1e-9);

  // Integer axes never get fractional steps, and a constant series still gets an axis around its value.
  const auto w = nice_ticks(4.0, 6.0, 8, true);
  CHECK(w.step == 1.0);
  const auto c = nice_ticks(7.0, 7.0, 5, true);
  CHECK(c.lo < 7.0);
  CHECK(c.hi > 7.0);

  CHECK_THROWS_WITH_AS(nice_ticks(std::numeric_limits<double>::quiet_NaN(), 1.0), doctest::Contains("not a finite interval"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(nice_ticks(2.0, 1.0), doctest::Contains("[2, 1]"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(nice_ticks(0.0, 1.0, 1), doctest::Contains("expected >= 2"), acttok::invalid_input);
}

TEST_CASE("tick_label uses the decimals the step needs") {
  using acttok::report::tick_label;
  CHECK(tick_label(0.25, 0.25) == "0.25");
  CHECK(tick_label(0.5, 0.25) == "0.50");
  CHECK(tick_label(10.0, 5.0) == "10");
  CHECK(tick_label(-0.4, 0.2) == "-0.4");
  CHECK(tick_label(20000.0, 5000.0) == "20k");
}

TEST_CASE("linear_scale maps domain ends to pixel ends, upside down for y") {
  const acttok::report::linear_scale y(0.0, 10.0, 200.0, 100.0);
  CHECK(y(0.0) == 200.0);
  CHECK(y(10.0) == 100.0);
  CHECK(y(2.5) == doctest::Approx(175.0));
  const acttok::report::linear_scale flat(3.0, 3.0, 0.0, 50.0);
  CHECK(flat(3.0) == 25.0);
}

TEST_CASE("svg_canvas writes a standalone document with escaped text and closed groups") {
  acttok::report::svg_canvas c(200, 100);
  c.text(10, 20, "A&B <1>");
  c.begin_clip(0, 0, 50, 50);
  c.polyline({{0, 0}, {10, 10}, {20, 5}}, {"#ff0000", 2.0, 1.0, "4 2"});
  c.polyline({{1, 1}}, {});  // a single point draws nothing
  const std::string s = c.str();  // the open clip group is closed by str()
  CHECK(s.rfind("<?xml", 0) == 0);
  CHECK(s.find("viewBox=\"0 0 200 100\"") != std::string::npos);
  CHECK(s.find("A&amp;B &lt;1&gt;") != std::string::npos);
  CHECK(count(s, "<polyline") == 1);
  CHECK(s.find("stroke-dasharray=\"4 2\"") != std::string::npos);
  CHECK(count(s, "<g ") == count(s, "</g>"));
  CHECK(s.find("</svg>") != std::string::npos);
  CHECK_THROWS_WITH_AS(acttok::report::svg_canvas(0, 10), doctest::Contains("expected positive"), acttok::invalid_input);
  acttok::report::svg_canvas d(10, 10);
  CHECK_THROWS_WITH_AS(d.end_clip(), doctest::Contains("no clip group is open"), acttok::invalid_input);
}

TEST_CASE("histogram bins: integer data is centred on integers, every value counted once") {
  const auto b = acttok::report::detail::make_bins({3, 3, 4, 7, 7, 7});
  CHECK(b.integer);
  CHECK(b.width == 1.0);
  CHECK(b.first_edge == 2.5);
  REQUIRE(b.counts.size() == 5);  // 3, 4, 5, 6, 7
  CHECK(b.counts[0] == 2);
  CHECK(b.counts[1] == 1);
  CHECK(b.counts[2] == 0);
  CHECK(b.counts[4] == 3);
  const auto r = acttok::report::detail::make_bins({0.1, 0.25, 0.9, 1.0});
  CHECK_FALSE(r.integer);
  double total = 0;
  for (const double n : r.counts) total += n;
  CHECK(total == 4);  // the maximum lands in the last bin, not past it
}

TEST_CASE("histogram_grid draws one bar per non-empty bin and labels every panel") {
  const acttok::report::figure_text text{"Title & more", "sub", "tokens per chunk", "% of chunks"};
  const auto svg = acttok::report::histogram_grid(text, {{"fast", {3, 3, 4, 7}, "mean 4.2"}, {"empty", {}, ""}}, 2).str();
  CHECK(svg.find("Title &amp; more") != std::string::npos);
  CHECK(svg.find(">fast<") != std::string::npos);
  CHECK(svg.find(">empty<") != std::string::npos);
  CHECK(svg.find(">no data<") != std::string::npos);
  CHECK(svg.find(">mean 4.2<") != std::string::npos);
  CHECK(count(svg, "fill=\"" + std::string(acttok::report::palette_color(0)) + "\"") == 3);  // bins 3, 4, 7
  CHECK(count(svg, ">% of chunks<") == 2);
  CHECK_THROWS_WITH_AS((void)acttok::report::histogram_grid(text, {}), doctest::Contains("no panels"),
                       acttok::invalid_input);
}

TEST_CASE("scatter_plot thins large series deterministically and rejects mismatched series") {
  acttok::report::xy_series s{"fast", {}, {}};
  for (int i = 0; i < 1000; ++i) {
    s.x.push_back(i % 37);
    s.y.push_back(i % 11);
  }
  const auto svg = acttok::report::scatter_plot({"t", "", "x", "y"}, {s}, {}, 100).str();
  CHECK(count(svg, "<circle") == 100 + 1);  // 100 markers and the legend's dot
  CHECK(svg.find(">fast<") != std::string::npos);
  s.y.pop_back();
  CHECK_THROWS_WITH_AS((void)acttok::report::scatter_plot({}, {s}), doctest::Contains("expected equal counts"),
                       acttok::invalid_input);
}

TEST_CASE("line_grid breaks lines at non-finite values and shares one legend") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  acttok::report::line_panel p{"episode 0 · a0", {{"original", {0, 1, 2, 3, 4}, {0, 1, nan, 1, 0}},
                                                  {"fast", {0, 1, 2, 3, 4}, {0, 0.9, 1.1, 0.9, 0.1}}}};
  const auto svg = acttok::report::line_grid({"t", "", "step", "value"}, {p, p}, 2).str();
  CHECK(count(svg, "<polyline") == 2 * 3);  // original split in two by the NaN, fast whole, in both panels
  CHECK(count(svg, ">original<") == 1);      // legend once, not per panel
  CHECK(count(svg, "episode 0 · a0") == 2);
}

TEST_CASE("text_table aligns by display width") {
  acttok::report::text_table t({"paradigm", "tokens"});
  t.add_row({"fast", acttok::report::format_mean_std(12.345, 3.21, 1)});
  t.add_row({"stable-fast", "9.0 ± 0.5"});
  const std::string s = t.render();
  std::istringstream in(s);
  std::string header, rule, a, b;
  std::getline(in, header);
  std::getline(in, rule);
  std::getline(in, a);
  std::getline(in, b);
  CHECK(a == "fast         12.3 ± 3.2");
  CHECK(b == "stable-fast   9.0 ± 0.5");
  CHECK(acttok::report::display_width(a) == acttok::report::display_width(header));
  CHECK(rule == std::string(acttok::report::display_width(header), '-'));
  CHECK_THROWS_WITH_AS(t.add_row({"x"}), doctest::Contains("has 1 cells, expected 2"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::report::text_table({}), doctest::Contains("no columns"), acttok::invalid_input);
}

TEST_CASE("number formatting") {
  using namespace acttok::report;
  CHECK(format_fixed(-0.0001, 2) == "0.00");
  CHECK(format_fixed(std::numeric_limits<double>::quiet_NaN(), 2) == "-");
  CHECK(format_sig(0.012345, 3) == "0.0123");
  CHECK(format_sig(123.45, 3) == "123");
  CHECK(format_sig(0.00001234, 3) == "1.23e-05");
  CHECK(format_rate(1234567) == "1.23M");
  CHECK(format_rate(45210) == "45.2k");
  CHECK(format_rate(812.4) == "812");
}

TEST_CASE("progress_bar draws to its stream after the delay and erases itself") {
  std::ostringstream out;
  {
    acttok::report::progress_options opt;
    opt.out = &out;
    opt.delay = std::chrono::milliseconds(0);
    opt.interval = std::chrono::milliseconds(0);
    opt.refresh_thread = false;
    acttok::report::progress_bar bar("work", 4, opt);
    bar.set_status("step one");
    bar.advance(2);
    CHECK(out.str().find("work [") != std::string::npos);
    CHECK(out.str().find(" 50%  2/4") != std::string::npos);
    CHECK(out.str().find("step one") != std::string::npos);
    bar.advance(2);
    CHECK(out.str().find("100%  4/4") != std::string::npos);
    CHECK(bar.done() == 4);
  }
  CHECK(out.str().find("\r\x1b[2K") != std::string::npos);  // erased at destruction

  std::ostringstream quiet;
  {
    acttok::report::progress_options opt;
    opt.out = &quiet;  // default delay: work shorter than a second shows nothing
    opt.refresh_thread = false;
    acttok::report::progress_bar bar("work", 10, opt);
    bar.advance(10);
    bar.finish();
    bar.finish();
  }
  CHECK(quiet.str().empty());

  acttok::report::progress_bar silent("work", 3, acttok::report::progress_options{});  // no stream
  silent.advance(3);
  CHECK(silent.done() == 3);
}
