// SPDX-License-Identifier: Apache-2.0
// acttok: laid_out<Tok> — any tokenizer behind an action layout (padding stripped before, restored after).
#pragma once

#include "acttok/core/checksum.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/file.hpp"
#include "acttok/core/layout.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/tokenizer.hpp"

#include <filesystem>
#include <span>
#include <utility>

namespace acttok {

/// A tokenizer of a model-width action vector: fit and encode see only the layout's real columns (the wrapped
/// tokenizer's D is real_width()), decode returns the model width with every padding column set to its group's
/// fill. The layout, with the per-group statistics recorded at fit, is saved in the same file as the tokenizer, so
/// a loaded tokenizer knows which columns are real. Works with every paradigm: it touches no policy.
template <class Tok>
class laid_out {
 public:
  using tokenizer_type = Tok;
  using code_value = typename Tok::code_value;
  using code = typename Tok::code;

  laid_out() = default;
  laid_out(Tok tok, action_layout layout) : tok_(std::move(tok)), layout_(std::move(layout)) {}

  /// Records the layout's group statistics and fits the tokenizer on the real columns of model-width episodes.
  /// @throws invalid_input if an episode's width differs from the layout's (named), or as Tok::fit
  void fit(const dataset<double>& data, const fit_options& opt = {}) {
    const dataset<double> real = layout_.strip(data);
    layout_.fit_stats(data);
    tok_.fit(real, opt);
  }

  /// Encodes a model-width chunk (its padding columns are ignored, whatever they hold).
  /// @throws invalid_input if the chunk's width is not the layout's, or as Tok::encode
  [[nodiscard]] code encode(const Eigen::Ref<const matrix_d>& chunk) const { return tok_.encode(layout_.strip(chunk)); }

  /// Decodes to a model-width chunk; never throws on bad code (as Tok::try_decode).
  [[nodiscard]] result<matrix_d> try_decode(std::span<const code_value> input, const decode_options& opt = {}) const {
    auto r = tok_.try_decode(input, opt);
    if (!r) return r;
    return layout_.restore(r.value());
  }

  /// try_decode, throwing decode_error with the reason.
  [[nodiscard]] matrix_d decode(std::span<const code_value> input, const decode_options& opt = {}) const {
    return try_decode(input, opt).value();
  }

  [[nodiscard]] const Tok& tokenizer() const noexcept { return tok_; }
  [[nodiscard]] const action_layout& layout() const noexcept { return layout_; }

  /// The wrapped tokenizer's file with the layout beside it, under one checksum.
  [[nodiscard]] json to_json() const {
    json content = {{"layout", layout_.to_json()}, {"tokenizer", tok_.to_json()}};
    const std::string text = content.dump();
    return {{"format", "acttok.laid_out"}, {"version", 1}, {"checksum", detail::checksum_text(text)},
            {"content", std::move(content)}};
  }

  /// @throws format_error on another format or version, a checksum mismatch, a malformed layout or tokenizer, or a
  ///         layout whose real width differs from the tokenizer's fitted D
  [[nodiscard]] static laid_out from_json(const json& j) {
    constexpr const char* where = "laid_out::load";
    const auto format = detail::get_field<std::string>(j, where, "format");
    if (format != "acttok.laid_out")
      detail::raise<format_error>(where, ": format is '", format, "', expected 'acttok.laid_out'");
    const auto version = detail::get_field<int>(j, where, "version");
    if (version != 1) detail::raise<format_error>(where, ": version ", version, " is not supported (expected 1)");
    const auto content = detail::get_field<json>(j, where, "content");
    const auto checksum = detail::get_field<std::string>(j, where, "checksum");
    if (checksum != detail::checksum_text(content.dump()))
      detail::raise<format_error>(where, ": checksum mismatch (", checksum, " recorded, ",
                                  detail::checksum_text(content.dump()), " computed): the file is damaged");
    laid_out out(Tok::from_json(detail::get_field<json>(content, where, "tokenizer")),
                 action_layout::from_json(detail::get_field<json>(content, where, "layout")));
    const index d = out.tok_.dims();
    if (d > 0 && d != out.layout_.real_width())
      detail::raise<format_error>(where, ": the layout has ", out.layout_.real_width(),
                                  " real columns but the tokenizer was fitted on D = ", d);
    return out;
  }

  void save(const std::filesystem::path& path) const {
    detail::write_file_atomically(path, to_json().dump(1) + "\n", "laid_out::save");
  }
  [[nodiscard]] static laid_out load(const std::filesystem::path& path) {
    const json j = detail::read_json_file(path, "laid_out::load");
    return detail::naming_file(path, "laid_out::load", [&] { return from_json(j); });
  }

 private:
  Tok tok_{};
  action_layout layout_{};
};

}  // namespace acttok
