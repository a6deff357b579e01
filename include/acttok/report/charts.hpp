// SPDX-License-Identifier: Apache-2.0
// acttok: report figures as standalone SVG (histogram grid, scatter plot, line-plot grid), no dependencies.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace acttok::report {

/// How one data series is drawn (line plots and scatter markers). Empty color: the palette color of its index.
struct series_style {
  std::string color;
  double width = 1.5;
  std::string dash;
  double opacity = 1.0;
};

/// Points (x[i], y[i]) with a legend name. x and y have the same length.
struct xy_series {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};

/// One histogram panel: the values whose distribution it shows, a panel title and an optional note printed in its
/// top-right corner (e.g. "mean 14.2 ± 3.1").
struct histogram_panel {
  std::string title;
  std::vector<double> values;
  std::string note;
};

/// One line-plot panel. Series i of every panel uses style i, so one shared legend explains all panels.
struct line_panel {
  std::string title;
  std::vector<xy_series> series;
};

/// Text around a figure.
struct figure_text {
  std::string title;
  std::string subtitle;  ///< one smaller line under the title (data set, settings)
  std::string x_label;
  std::string y_label;
};

namespace detail {

/// A rectangle in pixels.
struct box {
  double x = 0, y = 0, w = 0, h = 0;
};

inline constexpr double panel_margin_left = 58;
inline constexpr double panel_margin_right = 14;
inline constexpr double panel_margin_top = 30;
inline constexpr double panel_margin_bottom = 42;
inline const std::string grid_color = "#e5e5e5";
inline const std::string axis_color = "#8a8a8a";
inline const std::string tick_text_color = "#555555";

/// Min and max of the finite values, or nullopt when there are none.
[[nodiscard]] inline std::optional<std::pair<double, double>> finite_range(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double x : v)
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  if (lo > hi) return std::nullopt;
  return std::pair{lo, hi};
}

/// Gridlines, axes, tick labels and axis labels of a plot area `p` whose data ranges are the ticks' [lo, hi].
inline void draw_frame(svg_canvas& c, const box& p, const tick_set& xt, const tick_set& yt, const std::string& x_label,
                       const std::string& y_label, const std::string& title) {
  const linear_scale sx(xt.lo, xt.hi, p.x, p.x + p.w), sy(yt.lo, yt.hi, p.y + p.h, p.y);
  const stroke grid{grid_color, 1.0, 1.0, ""};
  const stroke axis{axis_color, 1.0, 1.0, ""};
  text_style tick{11.0, text_anchor::middle, tick_text_color, false, 0.0};
  for (const double v : xt.values) {
    const double x = sx(v);
    c.line(x, p.y, x, p.y + p.h, grid);
    c.line(x, p.y + p.h, x, p.y + p.h + 4, axis);
    c.text(x, p.y + p.h + 16, tick_label(v, xt.step), tick);
  }
  tick.anchor = text_anchor::end;
  for (const double v : yt.values) {
    const double y = sy(v);
    c.line(p.x, y, p.x + p.w, y, grid);
    c.line(p.x - 4, y, p.x, y, axis);
    c.text(p.x - 7, y + 4, tick_label(v, yt.step), tick);
  }
  c.line(p.x, p.y + p.h, p.x + p.w, p.y + p.h, axis);
  c.line(p.x, p.y, p.x, p.y + p.h, axis);
  if (!x_label.empty()) c.text(p.x + p.w / 2, p.y + p.h + 34, x_label, {12.0, text_anchor::middle, "#333333", false, 0.0});
  if (!y_label.empty())
    c.text(p.x - 44, p.y + p.h / 2, y_label, {12.0, text_anchor::middle, "#333333", false, -90.0});
  if (!title.empty()) c.text(p.x, p.y - 10, title, {13.0, text_anchor::start, "#222222", true, 0.0});
}

/// Title and subtitle at the top of a figure; returns the y where content may start.
inline double draw_header(svg_canvas& c, const figure_text& t) {
  double y = 12;
  if (!t.title.empty()) {
    c.text(16, y + 18, t.title, {17.0, text_anchor::start, "#111111", true, 0.0});
    y += 26;
  }
  if (!t.subtitle.empty()) {
    c.text(16, y + 14, t.subtitle, {12.0, text_anchor::start, "#666666", false, 0.0});
    y += 20;
  }
  return y + 6;
}

/// A legend entry: a line swatch (lines) or a dot (markers).
struct legend_entry {
  std::string name;
  series_style style;
  bool marker = false;
};

/// Lays the legend out left to right from (x, y), wrapping at x + max_width; returns the height used. With
/// `draw` false it only measures (figures size themselves before drawing).
inline double legend(svg_canvas* c, double x, double y, double max_width, const std::vector<legend_entry>& entries) {
  constexpr double row = 20, swatch = 22, gap = 18, size = 12;
  double cx = x, cy = y;
  for (const auto& e : entries) {
    const double w = swatch + 6 + text_width(e.name, size);
    if (cx > x && cx + w > x + max_width) {
      cx = x;
      cy += row;
    }
    if (c != nullptr) {
      if (e.marker) c->circle(cx + swatch / 2, cy + row / 2, 4, e.style.color, std::max(0.6, e.style.opacity));
      else c->line(cx, cy + row / 2, cx + swatch, cy + row / 2, {e.style.color, std::max(2.0, e.style.width), 1.0, e.style.dash});
      c->text(cx + swatch + 6, cy + row / 2 + 4, e.name, {size, text_anchor::start, "#333333", false, 0.0});
    }
    cx += w + gap;
  }
  return entries.empty() ? 0.0 : cy - y + row;
}

/// A figure of one plot under its header and legend: the canvas sized for them, and the plot's box on it.
struct legend_figure {
  svg_canvas canvas;
  box plot;
};

/// Draws the header and the legend across `width` and places a plot of height `plot_h` below them.
[[nodiscard]] inline legend_figure figure_with_legend(const figure_text& text, const std::vector<legend_entry>& entries,
                                                      double width, double plot_h) {
  svg_canvas measure(1, 1);
  const double header = draw_header(measure, text);
  const double legend_h = legend(nullptr, 16 + panel_margin_left, 0, width - 90, entries);
  legend_figure f{svg_canvas(width, header + legend_h + plot_h + panel_margin_top + panel_margin_bottom),
                  box{16 + panel_margin_left, header + legend_h + panel_margin_top - 12,
                      width - 32 - panel_margin_left - panel_margin_right, plot_h}};
  draw_header(f.canvas, text);
  legend(&f.canvas, 16 + panel_margin_left, header, width - 90, entries);
  return f;
}

/// Fills unset colors from the palette.
[[nodiscard]] inline series_style resolve(const std::vector<series_style>& styles, std::size_t i) {
  series_style s = i < styles.size() ? styles[i] : series_style{};
  if (s.color.empty()) s.color = std::string(palette_color(i));
  return s;
}

/// Histogram bins of `values`: integer data gets bins centred on integers (a token count of 12 is the bar over 12),
/// real data gets bins on nice boundaries; about `target` bins either way.
struct bins {
  double first_edge = 0;
  double width = 1;
  bool integer = false;  ///< integer data: bins centred on integers
  std::vector<double> counts;
};

[[nodiscard]] inline bins make_bins(const std::vector<double>& values, int target = 30) {
  bins b;
  const auto range = finite_range(values);
  if (!range) return b;
  const bool integer = std::all_of(values.begin(), values.end(), [](double v) { return !std::isfinite(v) || v == std::round(v); });
  b.integer = integer;
  if (integer) {
    const double span = range->second - range->first + 1;
    const double raw = std::max(1.0, std::ceil(span / target));
    // round the width up to 1, 2, 5 × 10^k so bin edges fall on readable numbers
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / mag;
    b.width = (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * mag;
    b.first_edge = std::floor(range->first / b.width) * b.width - 0.5;
  } else {
    const tick_set t = nice_ticks(range->first, range->second, target);
    b.width = t.step;
    b.first_edge = t.lo;
  }
  const auto n = static_cast<std::size_t>(std::floor((range->second - b.first_edge) / b.width)) + 1;
  b.counts.assign(n, 0.0);
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    auto k = static_cast<std::size_t>(std::floor((v - b.first_edge) / b.width));
    b.counts[std::min(k, n - 1)] += 1.0;
  }
  return b;
}

}  // namespace detail

/// A grid of histograms, one panel per entry (each with its own x range, since paradigms' token counts differ by
/// an order of magnitude), y in percent of the panel's values so panels compare.
/// @param columns  panels per row (at least 1)
/// @throws invalid_input if there are no panels or columns < 1
[[nodiscard]] inline svg_canvas histogram_grid(const figure_text& text, const std::vector<histogram_panel>& panels,
                                               int columns = 3) {
  if (panels.empty()) acttok::detail::raise<invalid_input>("report::histogram_grid: no panels to draw");
  if (columns < 1) acttok::detail::raise<invalid_input>("report::histogram_grid: columns is ", columns, ", expected >= 1");
  constexpr double cell_w = 330, cell_h = 230;
  const auto cols = std::min<std::size_t>(static_cast<std::size_t>(columns), panels.size());
  const std::size_t rows = (panels.size() + cols - 1) / cols;
  svg_canvas measure(1, 1);
  const double header = detail::draw_header(measure, text);
  svg_canvas c(static_cast<double>(cols) * cell_w + 20, header + static_cast<double>(rows) * cell_h + 8);
  detail::draw_header(c, text);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const double ox = 10 + static_cast<double>(i % cols) * cell_w, oy = header + static_cast<double>(i / cols) * cell_h;
    const detail::box p{ox + detail::panel_margin_left, oy + detail::panel_margin_top,
                        cell_w - detail::panel_margin_left - detail::panel_margin_right,
                        cell_h - detail::panel_margin_top - detail::panel_margin_bottom};
    const auto& panel = panels[i];
    const detail::bins b = detail::make_bins(panel.values);
    double total = 0;
    for (const double n : b.counts) total += n;
    if (b.counts.empty() || total == 0) {
      detail::draw_frame(c, p, nice_ticks(0, 1), nice_ticks(0, 100), text.x_label, text.y_label, panel.title);
      c.text(p.x + p.w / 2, p.y + p.h / 2, "no data", {12.0, text_anchor::middle, "#999999", false, 0.0});
      continue;
    }
    double peak = 0;
    for (const double n : b.counts) peak = std::max(peak, 100.0 * n / total);
    const double last_edge = b.first_edge + b.width * static_cast<double>(b.counts.size());
    // A single tall bar would fill the panel; at least 8 bin widths keep it a bar with context either side.
    const double span = std::max(last_edge - b.first_edge, 8 * b.width);
    const double mid = 0.5 * (b.first_edge + last_edge);
    const tick_set xt = nice_ticks(mid - span / 2, mid + span / 2, 6, b.integer);
    const tick_set yt = nice_ticks(0, std::min(100.0, peak * 1.08), 5);  // a share never exceeds 100%
    detail::draw_frame(c, p, xt, yt, text.x_label, text.y_label, panel.title);
    const linear_scale sx(xt.lo, xt.hi, p.x, p.x + p.w), sy(yt.lo, yt.hi, p.y + p.h, p.y);
    const std::string color(palette_color(i));
    const stroke edge{"#ffffff", 0.6, 1.0, ""};
    for (std::size_t k = 0; k < b.counts.size(); ++k) {
      if (b.counts[k] == 0) continue;
      const double x0 = sx(b.first_edge + b.width * static_cast<double>(k));
      const double x1 = sx(b.first_edge + b.width * static_cast<double>(k + 1));
      const double y = sy(100.0 * b.counts[k] / total);
      c.rect(x0, y, x1 - x0, p.y + p.h - y, color, 0.85, &edge);
    }
    if (!panel.note.empty())
      c.text(p.x + p.w - 4, p.y + 14, panel.note, {11.0, text_anchor::end, "#444444", false, 0.0});
  }
  return c;
}

/// One scatter plot of several series (markers, translucent so overplotting shows as density), with a legend
/// under the title. Series with more than `max_points` points are thinned with a fixed stride (deterministic).
/// @throws invalid_input if a series' x and y differ in length or no series has a finite point
[[nodiscard]] inline svg_canvas scatter_plot(const figure_text& text, const std::vector<xy_series>& series,
                                             const std::vector<series_style>& styles = {},
                                             std::size_t max_points = 2500) {
  std::vector<double> xs, ys;
  std::vector<detail::legend_entry> entries;
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i].x.size() != series[i].y.size())
      acttok::detail::raise<invalid_input>("report::scatter_plot: series '", series[i].name, "' has ", series[i].x.size(),
                                   " x values and ", series[i].y.size(), " y values, expected equal counts");
    xs.insert(xs.end(), series[i].x.begin(), series[i].x.end());
    ys.insert(ys.end(), series[i].y.begin(), series[i].y.end());
    entries.push_back({series[i].name, detail::resolve(styles, i), true});
  }
  const auto rx = detail::finite_range(xs), ry = detail::finite_range(ys);
  if (!rx || !ry) acttok::detail::raise<invalid_input>("report::scatter_plot: no finite points to draw");
  auto [c, p] = detail::figure_with_legend(text, entries, 720, 400);
  const auto integral = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return !std::isfinite(x) || x == std::round(x); });
  };
  const tick_set xt = nice_ticks(std::min(0.0, rx->first), rx->second, 7, integral(xs));
  const tick_set yt = nice_ticks(std::min(0.0, ry->first), ry->second, 6, integral(ys));
  detail::draw_frame(c, p, xt, yt, text.x_label, text.y_label, "");
  const linear_scale sx(xt.lo, xt.hi, p.x, p.x + p.w), sy(yt.lo, yt.hi, p.y + p.h, p.y);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto style = detail::resolve(styles, i);
    const auto& s = series[i];
    const std::size_t stride = s.x.size() > max_points ? (s.x.size() + max_points - 1) / max_points : 1;
    for (std::size_t k = 0; k < s.x.size(); k += stride)
      if (std::isfinite(s.x[k]) && std::isfinite(s.y[k]))
        c.circle(sx(s.x[k]), sy(s.y[k]), 2.8, style.color, style.opacity < 1.0 ? style.opacity : 0.35);
  }
  return std::move(c);  // a structured binding is not moved from implicitly
}

/// A grid of line plots with one shared legend (series i has style i in every panel), e.g. original against
/// reconstructed trajectories: rows are episodes, columns are action dimensions.
/// @throws invalid_input if there are no panels, columns < 1, or a series' x and y differ in length
[[nodiscard]] inline svg_canvas line_grid(const figure_text& text, const std::vector<line_panel>& panels, int columns,
                                          const std::vector<series_style>& styles = {}) {
  if (panels.empty()) acttok::detail::raise<invalid_input>("report::line_grid: no panels to draw");
  if (columns < 1) acttok::detail::raise<invalid_input>("report::line_grid: columns is ", columns, ", expected >= 1");
  constexpr double cell_w = 330, cell_h = 220;
  const auto cols = std::min<std::size_t>(static_cast<std::size_t>(columns), panels.size());
  const std::size_t rows = (panels.size() + cols - 1) / cols;
  const double width = static_cast<double>(cols) * cell_w + 20;
  std::vector<detail::legend_entry> entries;
  for (std::size_t i = 0; i < panels.front().series.size(); ++i)
    entries.push_back({panels.front().series[i].name, detail::resolve(styles, i), false});
  svg_canvas measure(1, 1);
  const double header = detail::draw_header(measure, text);
  const double legend_h = detail::legend(nullptr, 26, 0, width - 40, entries) + 4;
  svg_canvas c(width, header + legend_h + static_cast<double>(rows) * cell_h + 8);
  detail::draw_header(c, text);
  detail::legend(&c, 26, header, width - 40, entries);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const double ox = 10 + static_cast<double>(i % cols) * cell_w;
    const double oy = header + legend_h + static_cast<double>(i / cols) * cell_h;
    const detail::box p{ox + detail::panel_margin_left, oy + detail::panel_margin_top,
                        cell_w - detail::panel_margin_left - detail::panel_margin_right,
                        cell_h - detail::panel_margin_top - detail::panel_margin_bottom};
    std::vector<double> xs, ys;
    for (const auto& s : panels[i].series) {
      if (s.x.size() != s.y.size())
        acttok::detail::raise<invalid_input>("report::line_grid: series '", s.name, "' has ", s.x.size(), " x values and ",
                                     s.y.size(), " y values, expected equal counts");
      xs.insert(xs.end(), s.x.begin(), s.x.end());
      ys.insert(ys.end(), s.y.begin(), s.y.end());
    }
    const auto rx = detail::finite_range(xs), ry = detail::finite_range(ys);
    if (!rx || !ry) {
      detail::draw_frame(c, p, nice_ticks(0, 1), nice_ticks(0, 1), text.x_label, text.y_label, panels[i].title);
      continue;
    }
    const double pad = 0.05 * (ry->second - ry->first);
    const tick_set xt = nice_ticks(rx->first, rx->second, 6, true);
    const tick_set yt = nice_ticks(ry->first - pad, ry->second + pad, 5);
    detail::draw_frame(c, p, xt, yt, text.x_label, text.y_label, panels[i].title);
    const linear_scale sx(xt.lo, xt.hi, p.x, p.x + p.w), sy(yt.lo, yt.hi, p.y + p.h, p.y);
    c.begin_clip(p.x, p.y - 2, p.w, p.h + 4);
    for (std::size_t k = 0; k < panels[i].series.size(); ++k) {
      const auto& s = panels[i].series[k];
      const auto style = detail::resolve(styles, k);
      // A non-finite value breaks the line rather than drawing through it.
      std::vector<std::pair<double, double>> pts;
      for (std::size_t j = 0; j <= s.x.size(); ++j) {
        if (j == s.x.size() || !std::isfinite(s.x[j]) || !std::isfinite(s.y[j])) {
          c.polyline(pts, {style.color, style.width, style.opacity, style.dash});
          pts.clear();
          continue;
        }
        pts.emplace_back(sx(s.x[j]), sy(s.y[j]));
      }
    }
    c.end_clip();
  }
  return c;
}

}  // namespace acttok::report
