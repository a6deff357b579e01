// SPDX-License-Identifier: Apache-2.0
// acttok: the action layout — which columns of a model's action vector are real, how they group, which are padding.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace acttok {

/// Normalization statistics of one group, one entry per dimension of the group (in the group's order): what
/// openpi's norm_stats and lerobot's dataset stats record, here kept beside the layout that says what they are of.
struct group_stats {
  std::vector<double> mean, std, q01, q99;  ///< q01/q99: numpy's linear-interpolation quantiles over all steps
  std::int64_t count = 0;                   ///< steps the statistics were computed from
  friend bool operator==(const group_stats&, const group_stats&) = default;
};

/// A named set of columns of the action vector: a real group (an arm's joints, a gripper) or padding.
struct action_group {
  std::string name;
  std::vector<index> dims;          ///< columns of the model-width action vector, in this group's order
  bool padding = false;             ///< padding columns carry no action: stripped before fit/encode, filled at decode
  double fill = 0.0;                ///< padding: the value decode writes (openpi pads with zeros)
  std::vector<std::string> names;   ///< optional per-column names (lerobot's features["action"]["names"])
  std::optional<group_stats> stats; ///< real groups: recorded at fit
  friend bool operator==(const action_group&, const action_group&) = default;
};

namespace policy {
/// The layout of a model's action vector of `width` columns: every column belongs to exactly one group; real
/// groups are what a tokenizer sees, padding groups are filled with their constant. openpi pads every robot's
/// actions with zeros to the model's action_dim (32 for pi0 / pi0-FAST; `transforms.pad_to_dim`) and slices the
/// first D columns back out, with no saved record of D: this type is that record.
/// The real columns, in increasing column order, form the tokenizer's action dimensions (`real_dims()`).
template <class = void>
class action_layout {
 public:
  static constexpr std::string_view kind = "action_layout";

  action_layout() = default;

  /// @throws invalid_input if width < 1, a group is empty or unnamed, a column is outside [0, width), a column is in
  ///         two groups (overlap), a column is in no group, names do not match the group's size, a fill is not
  ///         finite, or no column is real
  action_layout(index width, std::vector<action_group> groups) : width_(width), groups_(std::move(groups)) {
    validate<invalid_input>("action_layout");
  }

  [[nodiscard]] index width() const noexcept { return width_; }
  [[nodiscard]] const std::vector<action_group>& groups() const noexcept { return groups_; }
  /// The real columns in increasing order: column j of a stripped chunk is column real_dims()[j] of the full one.
  [[nodiscard]] const std::vector<index>& real_dims() const noexcept { return real_; }
  [[nodiscard]] index real_width() const noexcept { return static_cast<index>(real_.size()); }
  /// mask[c] is true where column c is padding.
  [[nodiscard]] std::vector<bool> padding_mask() const {
    std::vector<bool> mask(static_cast<std::size_t>(width_), false);
    for (const auto& g : groups_)
      if (g.padding)
        for (const index c : g.dims) mask[static_cast<std::size_t>(c)] = true;
    return mask;
  }
  /// The group called `name`. @throws invalid_input if there is none
  [[nodiscard]] const action_group& group(std::string_view name) const {
    for (const auto& g : groups_)
      if (g.name == name) return g;
    detail::raise<invalid_input>("action_layout::group: no group is called '", name, "' (", groups_.size(),
                                 " groups)");
  }

  /// The real columns of a model-width chunk (n × width → n × real_width()).
  /// @throws invalid_input if the chunk does not have width() columns
  [[nodiscard]] matrix_d strip(const Eigen::Ref<const matrix_d>& full) const {
    check_width(full.cols(), width_, "action_layout::strip", "the model width");
    matrix_d out(full.rows(), real_width());
    for (index j = 0; j < real_width(); ++j) out.col(j) = full.col(real_[static_cast<std::size_t>(j)]);
    return out;
  }

  /// A model-width chunk from its real columns, padding columns set to their group's fill.
  /// @throws invalid_input if the chunk does not have real_width() columns
  [[nodiscard]] matrix_d restore(const Eigen::Ref<const matrix_d>& real) const {
    check_width(real.cols(), real_width(), "action_layout::restore", "the real width");
    matrix_d out(real.rows(), width_);
    for (const auto& g : groups_)
      if (g.padding)
        for (const index c : g.dims) out.col(c).setConstant(g.fill);
    for (index j = 0; j < real_width(); ++j) out.col(real_[static_cast<std::size_t>(j)]) = real.col(j);
    return out;
  }

  /// Strips every episode of a model-width dataset.
  /// @throws invalid_input naming the episode whose width is wrong
  [[nodiscard]] dataset<double> strip(const dataset<double>& data) const {
    dataset<double> out;
    out.reserve(data.size());
    for (std::size_t e = 0; e < data.size(); ++e) {
      if (data[e].cols() != width_)
        detail::raise<invalid_input>("action_layout::strip: episode ", e, " has ", data[e].cols(),
                                     " columns, expected the model width ", width_);
      out.push_back(strip(data[e]));
    }
    return out;
  }

  /// Records mean, standard deviation (population, numpy's default) and the 1% / 99% quantiles of every real group's
  /// columns over all steps of a model-width dataset.
  /// @throws invalid_input on an empty dataset, a wrong width, or a non-finite value in a real column
  void fit_stats(const dataset<double>& data) {
    constexpr std::string_view where = "action_layout::fit_stats";
    std::int64_t steps = 0;
    for (std::size_t e = 0; e < data.size(); ++e) {
      if (data[e].cols() != width_)
        detail::raise<invalid_input>(where, ": episode ", e, " has ", data[e].cols(), " columns, expected ", width_);
      steps += data[e].rows();
    }
    if (steps == 0) detail::raise<invalid_input>(where, ": the dataset has no steps");
    std::vector<double> column(static_cast<std::size_t>(steps));
    for (auto& g : groups_) {
      if (g.padding) continue;
      group_stats s;
      s.count = steps;
      for (const index c : g.dims) {
        std::size_t k = 0;
        double sum = 0.0;
        for (std::size_t e = 0; e < data.size(); ++e)
          for (index r = 0; r < data[e].rows(); ++r) {
            const double v = data[e](r, c);
            if (!std::isfinite(v))
              detail::raise<invalid_input>(where, ": episode ", e, " row ", r, " column ", c, " (group '", g.name,
                                           "') is ", v, ", expected a finite value");
            column[k++] = v;
            sum += v;
          }
        const double mean = sum / static_cast<double>(steps);
        double sq = 0.0;
        for (const double v : column) sq += (v - mean) * (v - mean);
        std::sort(column.begin(), column.end());
        s.mean.push_back(mean);
        s.std.push_back(std::sqrt(sq / static_cast<double>(steps)));
        s.q01.push_back(sorted_quantile(column, 0.01));
        s.q99.push_back(sorted_quantile(column, 0.99));
      }
      g.stats = std::move(s);
    }
  }

  [[nodiscard]] json to_json() const {
    json groups = json::array();
    for (const auto& g : groups_) {
      json jg = {{"name", g.name}, {"dims", g.dims}, {"padding", g.padding}, {"fill", g.fill}, {"names", g.names}};
      if (g.stats)
        jg["stats"] = {{"mean", g.stats->mean}, {"std", g.stats->std}, {"q01", g.stats->q01},
                       {"q99", g.stats->q99},   {"count", g.stats->count}};
      groups.push_back(std::move(jg));
    }
    return {{"kind", kind}, {"width", width_}, {"groups", std::move(groups)}};
  }

  /// Inverse of to_json. @throws format_error on a malformed field or a layout that fails validation (named)
  [[nodiscard]] static action_layout from_json(const json& j) {
    constexpr std::string_view where = "action_layout::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    action_layout out;
    out.width_ = detail::get_field<index>(j, where, "width");
    const auto groups = detail::get_field<json>(j, where, "groups");
    if (!groups.is_array()) detail::raise<format_error>(where, ": field 'groups' is not an array");
    for (const json& jg : groups) {
      action_group g;
      g.name = detail::get_field<std::string>(jg, where, "name");
      g.dims = detail::get_field<std::vector<index>>(jg, where, "dims");
      g.padding = detail::get_field<bool>(jg, where, "padding");
      g.fill = detail::get_field<double>(jg, where, "fill");
      g.names = detail::get_field<std::vector<std::string>>(jg, where, "names");
      if (jg.contains("stats")) {
        const json& js = jg["stats"];
        group_stats s{detail::get_field<std::vector<double>>(js, where, "mean"),
                      detail::get_field<std::vector<double>>(js, where, "std"),
                      detail::get_field<std::vector<double>>(js, where, "q01"),
                      detail::get_field<std::vector<double>>(js, where, "q99"),
                      detail::get_field<std::int64_t>(js, where, "count")};
        g.stats = std::move(s);
      }
      out.groups_.push_back(std::move(g));
    }
    out.validate<format_error>(where);
    return out;
  }

  friend bool operator==(const action_layout& a, const action_layout& b) {
    return a.width_ == b.width_ && a.groups_ == b.groups_;
  }

 private:
  static void check_width(index got, index want, std::string_view where, std::string_view what) {
    if (got != want)
      detail::raise<invalid_input>(where, ": chunk has ", got, " columns, expected ", what, " ", want);
  }

  static double sorted_quantile(const std::vector<double>& v, double q) {
    const double h = static_cast<double>(v.size() - 1) * q;
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  }

  template <class E>
  void validate(std::string_view where) {
    if (width_ < 1) detail::raise<E>(where, ": width is ", width_, ", expected at least 1");
    std::vector<int> owner(static_cast<std::size_t>(width_), -1);
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      const auto& g = groups_[gi];
      if (g.name.empty()) detail::raise<E>(where, ": group ", gi, " has no name");
      for (std::size_t gj = 0; gj < gi; ++gj)
        if (groups_[gj].name == g.name) detail::raise<E>(where, ": two groups are called '", g.name, "'");
      if (g.dims.empty()) detail::raise<E>(where, ": group '", g.name, "' has no columns");
      if (!g.names.empty() && g.names.size() != g.dims.size())
        detail::raise<E>(where, ": group '", g.name, "' has ", g.names.size(), " names for ", g.dims.size(),
                         " columns");
      if (!std::isfinite(g.fill)) detail::raise<E>(where, ": group '", g.name, "' fill is ", g.fill, ", expected finite");
      if (g.stats && g.padding) detail::raise<E>(where, ": padding group '", g.name, "' has statistics");
      if (g.stats) {
        const auto n = g.dims.size();
        const auto& s = *g.stats;
        if (s.mean.size() != n || s.std.size() != n || s.q01.size() != n || s.q99.size() != n)
          detail::raise<E>(where, ": group '", g.name, "' statistics have ", s.mean.size(), "/", s.std.size(), "/",
                           s.q01.size(), "/", s.q99.size(), " entries (mean/std/q01/q99), expected ", n);
      }
      for (const index c : g.dims) {
        if (c < 0 || c >= width_)
          detail::raise<E>(where, ": group '", g.name, "' has column ", c, ", outside [0, ", width_, ")");
        int& o = owner[static_cast<std::size_t>(c)];
        if (o >= 0)
          detail::raise<E>(where, ": column ", c, " is in group '", groups_[static_cast<std::size_t>(o)].name,
                           "' and in group '", g.name, "' (groups overlap)");
        o = static_cast<int>(gi);
      }
    }
    real_.clear();
    for (index c = 0; c < width_; ++c) {
      const int o = owner[static_cast<std::size_t>(c)];
      if (o < 0) detail::raise<E>(where, ": column ", c, " of the width ", width_, " is in no group");
      if (!groups_[static_cast<std::size_t>(o)].padding) real_.push_back(c);
    }
    if (real_.empty()) detail::raise<E>(where, ": every column of the width ", width_, " is padding");
  }

  index width_ = 0;
  std::vector<action_group> groups_;
  std::vector<index> real_;  // derived: real columns in increasing order
};
}  // namespace policy
using action_layout = policy::action_layout<>;

static_assert(Serializable<action_layout>);

/// A layout with the given real groups laid out one after another from column 0, then zero padding up to
/// `model_width` (openpi's `pad_to_dim`: zeros appended after the robot's D columns; pi0 / pi0-FAST use 32).
/// Each real group is (name, column count, optional names).
/// @throws invalid_input if the groups take more than model_width columns, or as action_layout
struct layout_group_spec {
  std::string name;
  index size = 0;
  std::vector<std::string> names{};
};
template <class = void>
[[nodiscard]] inline action_layout openpi_layout(const std::vector<layout_group_spec>& real, index model_width = 32) {
  std::vector<action_group> groups;
  index next = 0;
  for (const auto& spec : real) {
    if (spec.size < 1)
      detail::raise<invalid_input>("openpi_layout: group '", spec.name, "' has size ", spec.size,
                                   ", expected at least 1");
    action_group g{spec.name, {}, false, 0.0, spec.names, std::nullopt};
    for (index i = 0; i < spec.size; ++i) g.dims.push_back(next++);
    groups.push_back(std::move(g));
  }
  if (next > model_width)
    detail::raise<invalid_input>("openpi_layout: the real groups take ", next, " columns, more than the model width ",
                                 model_width);
  if (next < model_width) {
    action_group pad{"padding", {}, true, 0.0, {}, std::nullopt};
    for (index c = next; c < model_width; ++c) pad.dims.push_back(c);
    groups.push_back(std::move(pad));
  }
  return action_layout(model_width, std::move(groups));
}

/// One group "action" of D columns named by lerobot's features["action"]["names"], zero-padded to model_width
/// (0: no padding).
/// @throws invalid_input if there are no names or more names than model_width
template <class = void>
[[nodiscard]] inline action_layout layout_from_names(const std::vector<std::string>& names, index model_width = 0) {
  const auto d = static_cast<index>(names.size());
  if (d == 0) detail::raise<invalid_input>("layout_from_names: no names given");
  return openpi_layout({{"action", d, names}}, model_width > 0 ? model_width : d);
}

/// ALOHA's 14 actions in lerobot's order and names (each arm: waist, shoulder, elbow, forearm_roll, wrist_angle,
/// wrist_rotate, then its gripper; left arm first), grouped per arm and gripper, zero-padded to model_width as
/// openpi's ALOHA configs do (32).
template <class = void>
[[nodiscard]] inline action_layout aloha_layout(index model_width = 32) {
  const auto arm = [](const std::string& side) {
    std::vector<std::string> n;
    for (const char* joint : {"waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate"})
      n.push_back(side + "_" + joint);
    return n;
  };
  return openpi_layout({{"left_arm", 6, arm("left")},
                        {"left_gripper", 1, {"left_gripper"}},
                        {"right_arm", 6, arm("right")},
                        {"right_gripper", 1, {"right_gripper"}}},
                       model_width);
}

}  // namespace acttok
