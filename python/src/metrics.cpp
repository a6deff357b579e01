// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: acttok.metrics, the headers' metrics (include/acttok/metrics/) on NumPy arrays.
#include "arrays.hpp"

#include <acttok/metrics/metrics.hpp>

#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

namespace acttok::python {
namespace {

matrix_d one_matrix(nb::handle x, std::string_view where) {
  const any_array a = as_array(x, where);
  check_real(a, 2, where);
  return view_2d(a).to_matrix();
}

smoothness_metric metric_of(const std::string& name) {
  if (name == "a_vi") return smoothness_metric::a_vi;
  if (name == "a_ai") return smoothness_metric::a_ai;
  detail::raise<invalid_input>("acttok.metrics: metric '", name, "' is unknown, expected a_vi or a_ai");
}

l1_reduction reduction_of(const std::string& name) {
  if (name == "sum") return l1_reduction::sum;
  if (name == "mean") return l1_reduction::mean;
  detail::raise<invalid_input>("acttok.metrics.success_under_l1: reduction '", name, "' is unknown, expected sum or mean");
}

nb::dict reconstruction_dict(const reconstruction_error& r) {
  nb::dict d;
  d["rows"] = r.rows;
  d["dims"] = r.dims;
  d["mae"] = r.mae;
  d["rmse"] = r.rmse;
  d["max_abs"] = r.max_abs;
  d["dim_mean_abs"] = r.dim_mean_abs;
  d["dim_std_abs"] = r.dim_std_abs;
  d["dim_max_abs"] = r.dim_max_abs;
  return d;
}

nb::dict length_dict(const length_stats& s) {
  nb::dict d;
  d["count"] = s.count;
  d["mean"] = s.mean;
  d["stddev"] = s.stddev;
  d["min"] = s.min;
  d["max"] = s.max;
  d["p5"] = s.p5;
  d["p50"] = s.p50;
  d["p95"] = s.p95;
  d["histogram"] = s.histogram;
  return d;
}

std::vector<std::int64_t> lengths_of(nb::handle obj) {
  std::vector<std::int64_t> out;
  for (nb::handle item : obj) {
    // A code (list or array) counts by its length; an integer is a length itself.
    if (PyLong_Check(item.ptr())) out.push_back(nb::cast<std::int64_t>(item));
    else out.push_back(static_cast<std::int64_t>(nb::len(item)));
  }
  return out;
}

}  // namespace

void bind_metrics(nb::module_& root) {
  using nb::arg;
  nb::module_ m = root.def_submodule("metrics", "Metrics of include/acttok/metrics/ on NumPy arrays.");
  m.def("a_vi", [](nb::handle x) { return a_vi(one_matrix(x, "acttok.metrics.a_vi")); }, arg("trajectory"),
        "Mean L1 norm of second differences of an (N, D) trajectory (Stable-FAST eq. 2; N >= 3).");
  m.def("a_ai", [](nb::handle x) { return a_ai(one_matrix(x, "acttok.metrics.a_ai")); }, arg("trajectory"),
        "Mean L1 norm of third differences of an (N, D) trajectory (Stable-FAST eq. 3; N >= 4).");
  m.def(
      "task_complexity",
      [](nb::handle demos, const std::string& metric) {
        return task_complexity(matrices_of_list(demos, "acttok.metrics.task_complexity"), metric_of(metric));
      },
      arg("demonstrations"), arg("metric") = "a_vi", "Mean smoothness metric over demonstrations.");
  m.def(
      "instability",
      [](nb::handle rollouts, nb::handle expert, const std::string& metric) {
        const auto r = matrices_of_list(rollouts, "acttok.metrics.instability");
        if (PyFloat_Check(expert.ptr()) || PyLong_Check(expert.ptr()))
          return instability(r, nb::cast<double>(expert), metric_of(metric));
        return instability(r, matrices_of_list(expert, "acttok.metrics.instability"), metric_of(metric));
      },
      arg("rollouts"), arg("expert"), arg("metric") = "a_vi",
      "Rollouts' task complexity minus the expert's (a number, or the demonstrations).");
  m.def(
      "reconstruction",
      [](nb::handle original, nb::handle reconstructed) {
        return reconstruction_dict(measure_reconstruction(one_matrix(original, "acttok.metrics.reconstruction"),
                                                          one_matrix(reconstructed, "acttok.metrics.reconstruction")));
      },
      arg("original"), arg("reconstructed"),
      "MAE, RMSE, max |error| and per-dimension mean, std, max |error| of two (N, D) arrays.");
  m.def(
      "token_stats", [](nb::handle codes) { return length_dict(token_length_stats(lengths_of(codes))); },
      arg("codes"), "Length statistics (mean, stddev, min, max, p5, p50, p95, histogram) of codes or lengths.");
  m.def(
      "compression_ratio",
      [](nb::handle chunks, nb::handle codes) {
        std::size_t values = 0;
        for (const auto& c : matrices_of_list(chunks, "acttok.metrics.compression_ratio"))
          values += static_cast<std::size_t>(c.size());
        std::size_t tokens = 0;
        for (const auto n : lengths_of(codes)) tokens += static_cast<std::size_t>(n);
        if (tokens == 0) detail::raise<invalid_input>("acttok.metrics.compression_ratio: the codes hold no tokens");
        return compression_ratio(values, tokens);
      },
      arg("chunks"), arg("codes"), "Σ H_i·D over Σ |code_i|.");
  m.def(
      "success_under_l1",
      [](nb::handle predicted, nb::handle truth, std::vector<double> thresholds, const std::string& reduction) {
        const auto p = matrices_of_list(predicted, "acttok.metrics.success_under_l1");
        const auto t = matrices_of_list(truth, "acttok.metrics.success_under_l1");
        if (p.size() != t.size())
          detail::raise<invalid_input>("acttok.metrics.success_under_l1: ", p.size(), " predictions but ", t.size(),
                                       " ground truths");
        success_accumulator acc(thresholds, reduction_of(reduction));
        for (std::size_t i = 0; i < p.size(); ++i) acc.add(p[i], t[i]);
        nb::list out;
        for (const auto& s : acc.result()) {
          nb::dict d;
          d["threshold"] = s.threshold;
          d["successes"] = s.successes;
          d["trials"] = s.trials;
          d["rate"] = s.rate;
          d["ci"] = nb::make_tuple(s.ci.lower, s.ci.upper);
          out.append(d);
        }
        return out;
      },
      arg("predicted"), arg("truth"),
      arg("thresholds") = std::vector<double>(default_l1_thresholds.begin(), default_l1_thresholds.end()),
      arg("reduction") = "sum",
      "Share of timesteps whose L1 error is below each threshold, with Wilson 95% intervals (chunks or episodes).");
  m.def(
      "wilson_interval",
      [](std::size_t successes, std::size_t trials, double z) {
        const auto ci = wilson_interval(successes, trials, z);
        return nb::make_tuple(ci.lower, ci.upper);
      },
      arg("successes"), arg("trials"), arg("z") = 1.959963984540054);
  m.def(
      "pearson_correlation", [](std::vector<double> x, std::vector<double> y) { return pearson_correlation(x, y); },
      arg("x"), arg("y"));
}

}  // namespace acttok::python
