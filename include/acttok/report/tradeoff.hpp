// SPDX-License-Identifier: Apache-2.0
// acttok: the trade-off figure of a sweep — code spent against reconstruction error, the Pareto front marked.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/report/charts.hpp"
#include "acttok/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace acttok::report {

/// One point of a trade-off: its series (a paradigm: one color each), a short label drawn beside it (the swept
/// values), its coordinates and whether it is on the Pareto front.
struct tradeoff_point {
  std::string series;
  std::string label;
  double x = 0, y = 0;
  bool front = false;
};

/// A scatter of `points` (x: a cost such as tokens per second, y: an error), one color per series in the order
/// they first appear, each point labelled, the Pareto-front points ringed and joined by a dashed staircase.
/// Points with a non-finite coordinate are left out.
/// @throws invalid_input if no point is finite
[[nodiscard]] inline svg_canvas tradeoff_chart(const figure_text& text, const std::vector<tradeoff_point>& points) {
  std::vector<std::string> series;
  std::vector<double> xs, ys;
  for (const auto& p : points) {
    if (std::find(series.begin(), series.end(), p.series) == series.end()) series.push_back(p.series);
    if (std::isfinite(p.x) && std::isfinite(p.y)) {
      xs.push_back(p.x);
      ys.push_back(p.y);
    }
  }
  if (xs.empty()) acttok::detail::raise<invalid_input>("report::tradeoff_chart: no point has finite coordinates");
  const auto color = [&](const std::string& name) {
    return std::string(palette_color(static_cast<std::size_t>(std::find(series.begin(), series.end(), name) -
                                                              series.begin())));
  };
  std::vector<detail::legend_entry> entries;
  for (const auto& name : series) entries.push_back({name, {color(name), 1.5, "", 1.0}, true});
  entries.push_back({"Pareto front", {"#222222", 1.5, "5 3", 1.0}, false});

  auto [c, box] = detail::figure_with_legend(text, entries, 760, 420);
  const auto [xlo, xhi] = *detail::finite_range(xs);
  const auto [ylo, yhi] = *detail::finite_range(ys);
  const tick_set xt = nice_ticks(std::min(0.0, xlo), xhi, 7);
  const tick_set yt = nice_ticks(std::min(0.0, ylo), yhi, 6);
  detail::draw_frame(c, box, xt, yt, text.x_label, text.y_label, "");
  const linear_scale sx(xt.lo, xt.hi, box.x, box.x + box.w), sy(yt.lo, yt.hi, box.y + box.h, box.y);

  std::vector<std::pair<double, double>> front;
  for (const auto& p : points)
    if (p.front && std::isfinite(p.x) && std::isfinite(p.y)) front.emplace_back(p.x, p.y);
  std::sort(front.begin(), front.end());
  std::vector<std::pair<double, double>> stairs;  // from each front point across to the next one's x, then down
  for (std::size_t i = 0; i < front.size(); ++i) {
    stairs.emplace_back(sx(front[i].first), sy(front[i].second));
    if (i + 1 < front.size()) stairs.emplace_back(sx(front[i + 1].first), sy(front[i].second));
  }
  c.polyline(stairs, {"#222222", 1.2, 0.8, "5 3"});
  for (const auto& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    const double px = sx(p.x), py = sy(p.y);
    c.circle(px, py, 4.2, color(p.series), 0.85);
    if (p.front) c.ring(px, py, 7.5, {"#222222", 1.4, 1.0, ""});
    if (!p.label.empty()) c.text(px + 9, py - 6, p.label, {10.0, text_anchor::start, "#444444", false, 0.0});
  }
  return std::move(c);  // a structured binding is not moved from implicitly
}

}  // namespace acttok::report
