// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: the paradigm registry's entry points (make from JSON options, names, batch calls) with
// the signatures any_tokenizer is getting, until it has them: the options of each paradigm's C++ *_options.
#pragma once

#include <acttok/any_tokenizer.hpp>
#include <acttok/core/parallel.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <concepts>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok::python::shim {

[[nodiscard]] inline std::vector<std::string> names() {
  std::vector<std::string> out(std::begin(any_tokenizer::paradigm_names), std::end(any_tokenizer::paradigm_names));
  out.emplace_back("fast-hf");
  return out;
}

/// Reads the fields of one paradigm's *_options from a JSON object, and refuses the keys it does not know.
class option_reader {
 public:
  option_reader(const nlohmann::json& options, std::string_view paradigm) : options_(options), paradigm_(paradigm) {
    if (!options_.is_object())
      detail::raise<invalid_input>("acttok::make: options must be a JSON object, got ", options_.dump());
  }

  template <class T>
  option_reader& read(const char* key, std::optional<T>& field) {
    T value{};
    read(key, value);
    if (options_.contains(key)) field = value;
    return *this;
  }

  template <class T>
  option_reader& read(const char* key, T& field) {
    known_.emplace_back(key);
    const auto it = options_.find(key);
    if (it == options_.end()) return *this;
    if constexpr (std::floating_point<T>) {
      if (!it->is_number())
        detail::raise<invalid_input>("acttok::make: option ", key, " is ", it->dump(), ", expected a number");
      field = it->template get<T>();
    } else {
      if (!it->is_number_integer() || (std::unsigned_integral<T> && it->template get<std::int64_t>() < 0))
        detail::raise<invalid_input>("acttok::make: option ", key, " is ", it->dump(), ", expected ",
                                     std::unsigned_integral<T> ? "a non-negative integer" : "an integer");
      field = it->template get<T>();
    }
    return *this;
  }

  /// @throws invalid_input naming the first key that was not read, and the known ones
  void finish() const {
    for (const auto& [key, value] : options_.items()) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string list;
      for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
      detail::raise<invalid_input>("acttok::make: unknown option '", key, "' for paradigm '", paradigm_,
                                   "', expected one of ", list);
    }
  }

 private:
  const nlohmann::json& options_;
  std::string_view paradigm_;
  std::vector<std::string> known_;
};

/// An unfitted tokenizer of `paradigm` whose options are the fields of its C++ *_options (horizon, stride,
/// vocab_size, scale, min_frequency, layers, codes, iterations, seed, bins, keep, degree, control_points, ...).
/// @throws invalid_input for an unknown paradigm, an unknown key (naming it and the known ones) or a bad value
[[nodiscard]] inline any_tokenizer make(std::string_view paradigm, const nlohmann::json& options) {
  option_reader r(options, paradigm);
  if (paradigm == "fast") {
    fast_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("scale", o.scale).read("vocab_size", o.vocab_size)
        .read("min_frequency", o.min_frequency).finish();
    return {"fast", make_fast(o)};
  }
  if (paradigm == "stable-fast") {
    stable_fast_options o;
    r.read("horizon", o.chunker.initial_length).read("stride", o.chunker.stride)
        .read("max_length", o.chunker.max_length).read("target", o.chunker.target).read("scale", o.scale)
        .read("vocab_size", o.vocab_size).read("min_frequency", o.min_frequency).finish();
    return {"stable-fast", make_stable_fast(o)};
  }
  if (paradigm == "vq") {
    vq_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("layers", o.layers).read("codes", o.codes)
        .read("iterations", o.iterations).read("seed", o.seed).finish();
    return {"vq", make_vq(o)};
  }
  if (paradigm == "binning") {
    binning_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("bins", o.bins).read("vocab_size", o.vocab_size)
        .finish();
    return {"binning", make_binning(o)};
  }
  if (paradigm == "fourier-flow") {
    fourier_flow_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("keep", o.keep).finish();
    return {"fourier-flow", make_fourier_flow(o)};
  }
  if (paradigm == "bspline") {
    bspline_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("degree", o.degree)
        .read("control_points", o.control_points).read("bins", o.bins).finish();
    return {"bspline", make_bspline(o)};
  }
  if (paradigm == "fast-hf") {
    fast_hf_options o;
    r.read("horizon", o.horizon).read("stride", o.stride).read("scale", o.scale).read("vocab_size", o.vocab_size)
        .finish();
    return {"fast-hf", make_fast_hf(o)};
  }
  return any_tokenizer::make(paradigm);  // throws, listing the known names
}

[[nodiscard]] inline std::vector<any_code> encode_batch(const any_tokenizer& tok, std::span<const matrix_d> chunks,
                                                        unsigned threads = 0) {
  std::vector<any_code> out(chunks.size());
  std::vector<std::optional<std::string>> errors(chunks.size());
  detail::parallel_for(chunks.size(), threads, [&](std::size_t i) {
    try {
      out[i] = tok.encode(chunks[i]);
    } catch (const invalid_input& e) {
      errors[i] = e.what();
    }
  });
  for (std::size_t i = 0; i < errors.size(); ++i)
    if (errors[i]) detail::raise<invalid_input>("any_tokenizer::encode_batch: chunk ", i, ": ", *errors[i]);
  return out;
}

[[nodiscard]] inline std::vector<result<matrix_d>> try_decode_batch(const any_tokenizer& tok,
                                                                    std::span<const any_code> codes,
                                                                    const decode_options& opt = {},
                                                                    unsigned threads = 0) {
  std::vector<std::optional<result<matrix_d>>> tmp(codes.size());
  detail::parallel_for(codes.size(), threads, [&](std::size_t i) { tmp[i].emplace(tok.try_decode(codes[i], opt)); });
  std::vector<result<matrix_d>> out;
  out.reserve(codes.size());
  for (auto& r : tmp) out.push_back(std::move(*r));
  return out;
}

[[nodiscard]] inline std::vector<matrix_d> decode_batch(const any_tokenizer& tok, std::span<const any_code> codes,
                                                        const decode_options& opt = {}, unsigned threads = 0) {
  auto results = try_decode_batch(tok, codes, opt, threads);
  std::vector<matrix_d> out;
  out.reserve(results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (!results[i]) detail::raise<decode_error>("any_tokenizer::decode_batch: code ", i, ": ", results[i].reason());
    out.push_back(std::move(results[i]).value());
  }
  return out;
}

}  // namespace acttok::python::shim
