// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: the paradigm registry's entry points (make from JSON options, names, batch calls) with
// the signatures any_tokenizer is getting; built on any_tokenizer::make(name, paradigm_options) until then.
#pragma once

#include <acttok/any_tokenizer.hpp>
#include <acttok/core/parallel.hpp>

#include <nlohmann/json.hpp>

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

/// An unfitted tokenizer of `paradigm` with the options in `options` (keys: horizon, stride, vocab_size, scale).
/// @throws invalid_input for an unknown paradigm, an unknown key (naming it and the known ones) or a bad value
[[nodiscard]] inline any_tokenizer make(std::string_view paradigm, const nlohmann::json& options) {
  constexpr const char* where = "acttok::make";
  if (!options.is_object()) detail::raise<invalid_input>(where, ": options must be a JSON object, got ", options.dump());
  paradigm_options po;
  for (const auto& [key, value] : options.items()) {
    const auto integer = [&] {
      if (!value.is_number_integer()) detail::raise<invalid_input>(where, ": option ", key, " is ", value.dump(), ", expected an integer");
      return value.get<std::int64_t>();
    };
    if (key == "horizon") po.horizon = integer();
    else if (key == "stride") po.stride = integer();
    else if (key == "vocab_size") po.vocab_size = integer();
    else if (key == "scale") {
      if (!value.is_number()) detail::raise<invalid_input>(where, ": option scale is ", value.dump(), ", expected a number");
      po.scale = value.get<double>();
    } else {
      detail::raise<invalid_input>(where, ": unknown option '", key, "' for paradigm '", paradigm,
                                   "', expected one of horizon, stride, vocab_size, scale");
    }
  }
  return any_tokenizer::make(paradigm, po);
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
