// SPDX-License-Identifier: Apache-2.0
// acttok tool: `fit`, `encode`, `decode` and `stats`.
#include "commands.hpp"

#include "checks.hpp"
#include "common.hpp"

#include <acttok/chunk/fixed.hpp>
#include <acttok/core/parallel.hpp>
#include <acttok/io/csv.hpp>
#include <acttok/metrics/smoothness.hpp>
#include <acttok/metrics/token_stats.hpp>
#include <acttok/normalize/quantile.hpp>
#include <acttok/report/progress.hpp>
#include <acttok/report/table.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace acttok::tool {
namespace {

// The longest chunk the options accept: acttok's default limit (a tokenizer file cannot hold a longer one).
constexpr index chunk_rows = limits{}.chunk_length;

// ---- fit ------------------------------------------------------------------------------------------------------

struct fit_cli {
  std::string paradigm;
  std::optional<std::string> data;
  synthetic_choice synth;
  std::string out;
  index horizon = 10;
  index stride = 1;
  std::int64_t vocab_size = 1024;
  double scale = 10.0;
  unsigned threads = 0;
};

void run_fit(const fit_cli& o) {
  const auto names = parse_paradigms(o.paradigm);
  if (names.size() != 1) throw usage_error("--paradigm: expected one paradigm, got " + std::to_string(names.size()));
  const labeled_dataset data = load_dataset(o.data, o.synth, o.threads);
  any_tokenizer tok = any_tokenizer::make_with(
      names.front(), {{"horizon", o.horizon}, {"stride", o.stride}, {"vocab_size", o.vocab_size}, {"scale", o.scale}});
  const stopwatch sw;
  {
    report::progress_bar bar("fit " + names.front(), 1);
    bar.set_status("fitting on " + data.name);
    tok.fit(data.episodes, fit_options{o.threads});
    bar.advance();
  }
  const double seconds = sw.seconds();
  tok.save(o.out);
  std::size_t chunks = 0;
  for (const auto& e : data.episodes) chunks += tok.windows(e).size();
  std::cout << "fitted " << tok.name() << " on " << data.name << " (" << data.episodes.size() << " episodes, "
            << data.steps() << " steps, " << data.dims() << " dims): " << chunks << " training chunks, "
            << (tok.is_discrete() ? "vocabulary " + std::to_string(tok.vocab_size()) : std::string("continuous code"))
            << ", " << report::format_fixed(seconds, 2) << " s; saved " << o.out << "\n";
}

// ---- encode ---------------------------------------------------------------------------------------------------

struct encode_cli {
  std::string tokenizer;
  std::string data;
  std::optional<index> horizon;
  std::optional<index> stride;
  unsigned threads = 0;
};

void run_encode(const encode_cli& o) {
  const any_tokenizer tok = load_tokenizer(o.tokenizer);
  const labeled_dataset data = load_dataset(o.data, {}, o.threads);
  if (tok.dims() > 0 && data.dims() != tok.dims())
    detail::raise<invalid_input>("encode: ", o.data, " has ", data.dims(), " action dimensions, but the tokenizer ",
                                 o.tokenizer, " was fitted on ", tok.dims());
  const index h = o.horizon.value_or(tok.max_length());
  const index s = o.stride.value_or(h);
  const fixed_chunker chunker(h, s);  // chunk exactly as asked, whatever chunker the tokenizer trained with
  struct item {
    std::size_t episode;
    window w;
  };
  std::vector<item> items;
  for (std::size_t k = 0; k < data.episodes.size(); ++k)
    for (const window w : chunker.windows(data.episodes[k].rows())) items.push_back({k, w});
  report::progress_bar bar("encode", items.size());
  // Blocks of chunks encoded on the thread pool and written in order: output streams while large files are encoded,
  // and the first chunk the tokenizer refuses (in file order) is the one reported. A block is cut into parts of
  // consecutive chunks, each written as JSON lines into one reused buffer of its own (a part stops at its first
  // refused chunk), so the lines are written straight to stdout without a string per chunk.
  constexpr std::size_t block = 8192;
  constexpr std::size_t part = 128;
  struct part_output {
    std::string text;
    std::size_t failed = 0;  // index in the block of the refused chunk, or the block's size
    std::string error;
  };
  std::vector<part_output> parts((std::min(block, items.size()) + part - 1) / part);
  for (std::size_t first = 0; first < items.size(); first += block) {
    const std::size_t n = std::min(block, items.size() - first);
    const std::size_t n_parts = (n + part - 1) / part;
    detail::parallel_for(n_parts, o.threads, [&](std::size_t k) {
      part_output& p = parts[k];
      p.text.clear();
      p.failed = n;
      for (std::size_t i = k * part, stop = std::min(n, i + part); i < stop; ++i) {
        const item& it = items[first + i];
        try {
          append_code_json(p.text, tok.encode(extract_window<double>(data.episodes[it.episode], it.w)));
        } catch (const acttok::error& err) {
          p.failed = i;
          p.error = err.what();
          return;
        }
        p.text += '\n';
      }
    });
    for (std::size_t k = 0; k < n_parts; ++k) {
      const part_output& p = parts[k];
      std::fwrite(p.text.data(), 1, p.text.size(), stdout);
      if (p.failed != n) {
        std::fflush(stdout);
        const item& it = items[first + p.failed];
        detail::raise<invalid_input>("encode: ", o.data, ": episode ", it.episode, ", chunk at step ", it.w.start,
                                     ": ", p.error);
      }
    }
    bar.advance(n);
  }
  std::fflush(stdout);
}

// ---- decode ---------------------------------------------------------------------------------------------------

struct decode_cli {
  std::string tokenizer;
  std::optional<index> horizon;
  std::optional<index> dims;
  std::string mode = "strict";
  bool report = false;
};

decode_mode parse_decode_mode(const std::string& name) {
  if (name == "strict") return decode_mode::strict;
  if (name == "reference") return decode_mode::reference;
  if (name == "relaxed") return decode_mode::relaxed;
  if (name == "hold") return decode_mode::hold;
  throw usage_error("decode: --mode is '" + name + "', expected strict, reference, relaxed or hold");
}

// Counts of what decode_with_report said over a file of codes.
struct decode_tally {
  std::size_t codes = 0;
  std::map<std::string, std::size_t> outcomes, reasons;
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> lengths;  // (found, expected) of wrong lengths
  std::map<std::string, std::size_t> first_line;                         // reason → first stdin line with it

  void add(const decode_report& r, std::size_t line) {
    ++codes;
    ++outcomes[std::string(to_string(r.outcome))];
    const std::string reason(to_string(r.reason));
    ++reasons[reason];
    first_line.emplace(reason, line);
    if (r.reason == decode_reason::wrong_length && r.symbols_found)
      ++lengths[{*r.symbols_found, r.symbols_expected}];
  }

  [[nodiscard]] std::string render(const std::string& mode) const {
    const auto rate = [&](std::size_t n) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f%%", codes == 0 ? 0.0 : 100.0 * double(n) / double(codes));
      return std::string(buf);
    };
    std::string out = "decode report: " + std::to_string(codes) + " codes, mode " + mode + "\n\n";
    using report::align;
    report::text_table outcome_table({"outcome", "codes", "rate"}, {align::left, align::right, align::right});
    for (const auto& [name, n] : outcomes) outcome_table.add_row({name, std::to_string(n), rate(n)});
    out += outcome_table.render() + "\n";
    report::text_table reason_table({"reason", "codes", "rate", "first line"},
                                    {align::left, align::right, align::right, align::right});
    for (const auto& [name, n] : reasons)
      reason_table.add_row({name, std::to_string(n), rate(n), std::to_string(first_line.at(name))});
    out += reason_table.render();
    if (!lengths.empty()) {
      out += "\nwrong lengths (symbols found / expected, 0: any multiple of D):";
      for (const auto& [fe, n] : lengths)
        out += " " + std::to_string(fe.first) + "/" + std::to_string(fe.second) + " x" + std::to_string(n);
      out += "\n";
    }
    return out;
  }
};

void run_decode(const decode_cli& o) {
  const any_tokenizer tok = load_tokenizer(o.tokenizer);
  decode_options opt;
  opt.horizon = o.horizon;
  opt.dims = o.dims;
  opt.mode = parse_decode_mode(o.mode);
  const index d = o.dims.value_or(tok.dims());
  if (d < 1)
    throw usage_error("decode: the tokenizer " + o.tokenizer + " accepts any action dimension; pass --dims D");
  std::string out = "episode,t";
  for (index c = 0; c < d; ++c) out += ",a" + std::to_string(c);
  out += '\n';
  std::string line;
  std::size_t line_number = 0, chunk = 0;
  std::array<char, 40> buf{};
  const limits lim;
  decode_tally tally;
  while (read_bounded_line(std::cin, line, lim.line_bytes, line_number + 1, "decode: stdin")) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // blank lines separate nothing
    const any_code code = code_from_json(line, line_number, tok.is_discrete());
    // hold: the last good action is the previous chunk's last row; before the first good chunk there is none, so
    // that code is decoded strictly (and counted as failed if it does not decode)
    decode_options line_opt = opt;
    if (opt.mode == decode_mode::hold && opt.hold_action.empty()) line_opt.mode = decode_mode::strict;
    decoded res = tok.decode_with_report(code, line_opt);
    if (opt.mode == decode_mode::hold && res.actions && res.report.outcome == decode_outcome::exact) {
      const matrix_d& m = res.actions.value();
      opt.hold_action.assign(m.row(m.rows() - 1).data(), m.row(m.rows() - 1).data() + m.cols());
    }
    if (o.report) {
      tally.add(res.report, line_number);
      continue;
    }
    if (!res.actions) detail::raise<decode_error>("decode: stdin line ", line_number, ": ", res.actions.reason());
    const matrix_d& m = res.actions.value();
    for (index t = 0; t < m.rows(); ++t) {
      out += std::to_string(chunk) + "," + std::to_string(t);
      for (index c = 0; c < m.cols(); ++c) {
        out += ',';
        out.append(buf.data(), detail::format_python_repr(m(t, c), buf.data()));
      }
      out += '\n';
    }
    ++chunk;
    if (out.size() > (1U << 16)) {
      std::fwrite(out.data(), 1, out.size(), stdout);
      out.clear();
    }
  }
  if (o.report) out = tally.render(o.mode);
  std::fwrite(out.data(), 1, out.size(), stdout);
  std::fflush(stdout);
}

// ---- stats ----------------------------------------------------------------------------------------------------

struct stats_cli {
  std::optional<std::string> data;
  synthetic_choice synth;
  std::optional<std::string> json_path;
};

void run_stats(const stats_cli& o) {
  const labeled_dataset data = load_dataset(o.data, o.synth);
  const auto dims = static_cast<std::size_t>(data.dims());
  std::vector<double> lengths;
  for (const auto& e : data.episodes) lengths.push_back(static_cast<double>(e.rows()));
  // Smoothness in raw units and in the quantile-normalized space compare (the latter is what compare reports).
  quantile_normalizer norm;
  norm.fit(data.episodes);
  std::vector<matrix_d> raw4, norm4;
  for (const auto& e : data.episodes)
    if (e.rows() >= 4) {
      raw4.push_back(e);
      norm4.push_back(norm.normalize(e));
    }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double avi_raw = raw4.empty() ? nan : task_complexity(raw4, smoothness_metric::a_vi);
  const double aai_raw = raw4.empty() ? nan : task_complexity(raw4, smoothness_metric::a_ai);
  const double avi_norm = norm4.empty() ? nan : task_complexity(norm4, smoothness_metric::a_vi);
  const double aai_norm = norm4.empty() ? nan : task_complexity(norm4, smoothness_metric::a_ai);

  report::text_table t({"dim", "column", "min", "max", "mean", "std", "q01", "q99", "A-VI"});
  nlohmann::json jdims = nlohmann::json::array();
  std::vector<double> column;
  for (std::size_t c = 0; c < dims; ++c) {
    column.clear();
    double avi_sum = 0;
    std::size_t avi_count = 0;
    for (const auto& e : data.episodes) {
      for (index r = 0; r < e.rows(); ++r) column.push_back(e(r, static_cast<index>(c)));
      if (e.rows() >= 3) {
        avi_sum += a_vi(matrix_d(e.col(static_cast<index>(c))));
        ++avi_count;
      }
    }
    const double avi = avi_count == 0 ? nan : avi_sum / static_cast<double>(avi_count);
    double mean = 0, var = 0;
    for (const double v : column) mean += v;
    mean /= static_cast<double>(column.size());
    for (const double v : column) var += (v - mean) * (v - mean);
    const double sd = std::sqrt(var / static_cast<double>(column.size()));
    const auto [mn, mx] = std::minmax_element(column.begin(), column.end());
    const double q01 = percentile(column, 1.0), q99 = percentile(column, 99.0);
    t.add_row({std::to_string(c), data.columns[c], report::format_sig(*mn, 4), report::format_sig(*mx, 4),
               report::format_sig(mean, 4), report::format_sig(sd, 3), report::format_sig(q01, 4),
               report::format_sig(q99, 4), report::format_sig(avi, 3)});
    jdims.push_back({{"column", data.columns[c]}, {"min", *mn}, {"max", *mx}, {"mean", mean}, {"std", sd},
                     {"q01", q01}, {"q99", q99}, {"a_vi", std::isfinite(avi) ? nlohmann::json(avi) : nlohmann::json()}});
  }
  const auto [lmin, lmax] = std::minmax_element(lengths.begin(), lengths.end());
  double lmean = 0;
  for (const double l : lengths) lmean += l;
  lmean /= static_cast<double>(lengths.size());
  std::cout << "acttok stats: " << data.name << " (" << dataset_source(o.data, o.synth) << ")\n"
            << "  episodes " << data.episodes.size() << ", steps " << data.steps() << ", dims " << dims
            << "; episode length min " << *lmin << ", mean " << report::format_fixed(lmean, 1) << ", max " << *lmax
            << "\n"
            << "  A-VI " << report::format_sig(avi_raw, 3) << ", A-AI " << report::format_sig(aai_raw, 3)
            << " (raw units); A-VI " << report::format_sig(avi_norm, 3) << ", A-AI " << report::format_sig(aai_norm, 3)
            << " (quantile-normalized); mean over the " << raw4.size() << " episodes with at least 4 steps\n\n"
            << t.render();
  if (o.json_path) {
    const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    nlohmann::json j = {{"dataset",
                         {{"name", data.name},
                          {"source", dataset_source(o.data, o.synth)},
                          {"episodes", data.episodes.size()},
                          {"steps", data.steps()},
                          {"dims", dims}}},
                        {"episode_length", {{"min", *lmin}, {"mean", lmean}, {"max", *lmax}}},
                        {"a_vi", num(avi_raw)},
                        {"a_ai", num(aai_raw)},
                        {"a_vi_normalized", num(avi_norm)},
                        {"a_ai_normalized", num(aai_norm)},
                        {"columns", jdims}};
    write_text_file(*o.json_path, j.dump(2) + "\n", "stats --json");
    std::cout << "wrote " << *o.json_path << "\n";
  }
}

// ---- Hugging Face files ---------------------------------------------------------------------------------------

struct export_cli {
  std::string tokenizer;
  std::string out;
};

void run_export_hf(const export_cli& o) {
  const any_tokenizer tok = load_tokenizer(o.tokenizer);
  const fast_hf* hf = tok.get<fast_hf>();
  if (hf == nullptr)
    detail::raise<invalid_input>("export-hf: ", o.tokenizer, " is a ", tok.name(),
                                 " tokenizer; only the Hugging Face compatible FAST has Hugging Face files (fit one "
                                 "with `acttok fit --paradigm fast-hf`, or import one with import-hf)");
  export_hf(*hf, o.out);
  std::cout << "wrote " << o.out << "/tokenizer.json, processor_config.json, tokenizer_config.json\n";
}

struct import_cli {
  std::string dir;
  std::string out;
};

void run_import_hf(const import_cli& o) {
  if (!std::filesystem::is_directory(o.dir))
    detail::raise<format_error>("import-hf: ", o.dir, " is not a directory (expected one holding tokenizer.json and "
                                "processor_config.json)");
  const any_tokenizer tok = load_tokenizer(o.dir);
  tok.save(o.out);
  std::cout << "imported " << o.dir << " (" << tok.name() << ", vocabulary " << tok.vocab_size() << ", "
            << (tok.dims() > 0 ? std::to_string(tok.dims()) + " dims" : std::string("any action dimension"))
            << "); saved " << o.out << "\n";
}

}  // namespace

void add_hf_commands(CLI::App& app) {
  auto e = std::make_shared<export_cli>();
  CLI::App* ex = app.add_subcommand(
      "export-hf", "Write a fast-hf tokenizer as a Hugging Face FAST directory (tokenizer.json, processor_config.json)");
  ex->add_option("--tokenizer", e->tokenizer, "A fast-hf acttok tokenizer file (or a Hugging Face directory)")
      ->required();
  ex->add_option("--out", e->out, "Directory to write (created if missing)")->required();
  ex->callback([e] { run_export_hf(*e); });

  auto i = std::make_shared<import_cli>();
  CLI::App* im = app.add_subcommand("import-hf", "Read a Hugging Face FAST directory and save it as an acttok file");
  im->add_option("dir", i->dir, "Directory holding tokenizer.json and processor_config.json")->required();
  im->add_option("--out", i->out, "acttok tokenizer file to write")->required();
  im->callback([i] { run_import_hf(*i); });
}

void add_fit_command(CLI::App& app) {
  auto o = std::make_shared<fit_cli>();
  CLI::App* cmd = app.add_subcommand("fit", "Fit one paradigm on a dataset and save the tokenizer file");
  cmd->add_option("--paradigm", o->paradigm,
                  "One of the registered paradigms: " + registered_paradigms() +
                      " (fast-hf: the Hugging Face compatible FAST, for export-hf)")
      ->required();
  cmd->add_option("--data", o->data, "Dataset file (.csv, .npy, .npz, .h5/.hdf5); default: built-in synthetic data");
  cmd->add_option("--synthetic", o->synth.preset, "Built-in dataset preset when there is no --data: 7d or 14d")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Where to save the fitted tokenizer (JSON)")->required();
  cmd->add_option("--horizon", o->horizon, "Chunk length H")->capture_default_str()->check(positive_up_to(chunk_rows));
  cmd->add_option("--stride", o->stride, "Training windows start every S steps")
      ->capture_default_str()
      ->check(positive_up_to(chunk_rows));
  cmd->add_option("--vocab-size", o->vocab_size, "BPE vocabulary (fast, stable-fast)")
      ->capture_default_str()
      ->check(positive_up_to(limits{}.vocab_size));
  cmd->add_option("--scale", o->scale, "DCT coefficient scale gamma (fast, stable-fast)")
      ->capture_default_str()
      ->check(positive_real());
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->capture_default_str();
  cmd->callback([o] { run_fit(*o); });
}

void add_encode_command(CLI::App& app) {
  auto o = std::make_shared<encode_cli>();
  CLI::App* cmd = app.add_subcommand(
      "encode", "Encode the chunks of a dataset: one JSON array of token ids (or reals) per chunk per line");
  cmd->add_option("--tokenizer", o->tokenizer, "An acttok tokenizer file or a Hugging Face FAST directory")
      ->required();
  cmd->add_option("--data", o->data, "Dataset file (.csv, .npy, .npz, .h5/.hdf5), used as given")->required();
  cmd->add_option("--horizon", o->horizon, "Chunk length H (default: the tokenizer's)")
      ->check(positive_up_to(chunk_rows));
  cmd->add_option("--stride", o->stride, "Chunks start every S steps (default: H)")
      ->check(positive_up_to(chunk_rows));
  cmd->add_option("--threads", o->threads, "Worker threads (0: all hardware threads)");
  cmd->callback([o] { run_encode(*o); });
}

void add_decode_command(CLI::App& app) {
  auto o = std::make_shared<decode_cli>();
  CLI::App* cmd = app.add_subcommand(
      "decode", "Decode JSON arrays (one per line, as encode prints them) from stdin into CSV on stdout; each chunk "
                "is one episode of the CSV");
  cmd->add_option("--tokenizer", o->tokenizer, "An acttok tokenizer file or a Hugging Face FAST directory")
      ->required();
  cmd->add_option("--horizon", o->horizon,
                  "Expected chunk length H: a code of another length is an error (default: the length each code "
                  "implies)")
      ->check(positive_up_to(chunk_rows));
  cmd->add_option("--dims", o->dims, "Action dimension, for a tokenizer that accepts any (Hugging Face, action_dim null)")
      ->check(positive_up_to(limits{}.dims));
  cmd->add_option("--mode", o->mode,
                  "What to do with a code that does not decode: strict (an error), reference (zeros), relaxed "
                  "(truncate or pad), hold (repeat the previous chunk's last action)")
      ->capture_default_str();
  cmd->add_flag("--report", o->report,
                "Print the outcome and reason rates over all codes (and the wrong lengths found) instead of the CSV; "
                "codes that do not decode are counted, not errors");
  cmd->callback([o] { run_decode(*o); });
}

void add_stats_command(CLI::App& app) {
  auto o = std::make_shared<stats_cli>();
  CLI::App* cmd = app.add_subcommand("stats", "Summarize a dataset: episodes, steps, dims, per-dimension ranges, "
                                              "A-VI / A-AI");
  cmd->add_option("--data", o->data, "Dataset file (.csv, .npy, .npz, .h5/.hdf5); default: built-in synthetic data");
  cmd->add_option("--synthetic", o->synth.preset, "Built-in dataset preset when there is no --data: 7d or 14d")
      ->capture_default_str();
  cmd->add_option("--json", o->json_path, "Also write the summary as JSON to this file");
  cmd->callback([o] { run_stats(*o); });
}

}  // namespace acttok::tool
