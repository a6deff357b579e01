// SPDX-License-Identifier: Apache-2.0
// acttok: a type-erased tokenizer so a program picks the paradigm at run time (the comparison tool does).
#pragma once

#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"
#include "acttok/runtime/constrained.hpp"

#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace acttok {

/// A code of any paradigm: token ids (discrete codecs) or reals (continuous codes).
using any_code = std::variant<std::vector<token_id>, std::vector<double>>;

/// Options shared by every paradigm when built by name; each paradigm reads what applies to it.
struct paradigm_options {
  index horizon = 10;             ///< chunk length H (Stable-FAST: the initial length of its calibration)
  index stride = 1;               ///< training chunks start every `stride` steps
  std::int64_t vocab_size = 1024; ///< BPE vocabulary (fast, stable-fast)
  double scale = 10.0;            ///< γ (fast, stable-fast)
};

namespace detail {
/// The codec automaton of a tokenizer, built on first use (thread-safe); a copy starts empty (it may be refitted).
class automaton_cache {
 public:
  automaton_cache() = default;
  automaton_cache(const automaton_cache&) {}
  automaton_cache& operator=(const automaton_cache&) {
    reset();
    return *this;
  }
  template <class Tok>
  [[nodiscard]] std::shared_ptr<const code_automaton> get(const Tok& tok) const {
    const std::lock_guard lock(mutex_);
    if (!value_) value_ = make_code_automaton(tok);
    return value_;
  }
  void reset() {
    const std::lock_guard lock(mutex_);
    value_.reset();
  }

 private:
  mutable std::mutex mutex_;
  mutable std::shared_ptr<const code_automaton> value_;
};
}  // namespace detail

/// Any tokenizer<...> behind one run-time interface. Copyable (deep copy), const methods are thread-safe like the
/// wrapped tokenizer's.
class any_tokenizer {
 public:
  /// The paradigm names `make` accepts, in the comparison tool's order.
  static constexpr std::string_view paradigm_names[] = {"fast", "stable-fast", "vq", "binning", "fourier-flow",
                                                        "bspline"};

  /// Wraps a concrete tokenizer under a paradigm name.
  template <class Tok>
  any_tokenizer(std::string name, Tok tok) : self_(std::make_shared<model<Tok>>(std::move(name), std::move(tok))) {}

  /// An unfitted tokenizer of a named paradigm. @throws invalid_input for an unknown name (listing the known ones)
  [[nodiscard]] static any_tokenizer make(std::string_view paradigm, const paradigm_options& o = {});

  /// Loads any acttok tokenizer file, choosing the paradigm from the policy kinds it records, or a Hugging Face
  /// FAST directory (tokenizer.json + processor_config.json) as "fast-hf".
  /// @throws format_error if the file is damaged or matches no known paradigm
  [[nodiscard]] static any_tokenizer load(const std::filesystem::path& path);

  [[nodiscard]] const std::string& name() const noexcept { return self_->name; }
  [[nodiscard]] bool is_discrete() const { return self_->is_discrete(); }
  [[nodiscard]] bool fitted() const { return self_->fitted(); }
  [[nodiscard]] index dims() const { return self_->dims(); }
  /// Distinct token ids (0 for continuous codes).
  [[nodiscard]] std::int64_t vocab_size() const { return self_->vocab_size(); }
  /// Longest chunk the chunker produces (H for fixed chunks).
  [[nodiscard]] index max_length() const { return self_->max_length(); }

  void fit(const dataset<double>& data, const fit_options& opt = {}) { own().fit(data, opt); }
  [[nodiscard]] std::vector<window> windows(const matrix_d& episode) const { return self_->windows(episode); }
  [[nodiscard]] std::vector<matrix_d> chunk(const matrix_d& episode) const { return self_->chunk(episode); }
  [[nodiscard]] any_code encode(const matrix_d& chunk) const { return self_->encode(chunk); }
  [[nodiscard]] result<matrix_d> try_decode(const any_code& code, const decode_options& opt = {}) const {
    return self_->try_decode(code, opt);
  }
  [[nodiscard]] matrix_d decode(const any_code& code, const decode_options& opt = {}) const {
    return try_decode(code, opt).value();
  }
  /// try_decode and what happened (tokenizer::decode_with_report).
  [[nodiscard]] decoded decode_with_report(const any_code& code, const decode_options& opt = {}) const {
    return self_->decode_with_report(code, opt);
  }
  /// Raw actions → the normalized space the tokenizer works in (where the comparison measures errors).
  [[nodiscard]] matrix_d normalize(const matrix_d& x) const { return self_->normalize(x); }
  /// Non-zero quantized coefficients of a normalized chunk (Stable-FAST's complexity).
  [[nodiscard]] index complexity(const matrix_d& normalized_chunk) const { return self_->complexity(normalized_chunk); }
  [[nodiscard]] json to_json() const { return self_->to_json(); }

  // ---- constrained decoding (discrete paradigms) ---------------------------------------------------------------

  /// The next-token constraint for chunks of horizon H and dimension D (defaults: make_symbol_target's — the
  /// chunker's lengths and the fitted D). The codec tables are built on first use and shared by every copy until
  /// the next fit; this call then allocates nothing.
  /// @throws invalid_input  for a continuous paradigm, an unfitted tokenizer, or a shape no code can have
  [[nodiscard]] code_constraint constraint(std::optional<index> horizon = std::nullopt,
                                           std::optional<index> dims = std::nullopt) const {
    return self_->constraint(horizon, dims);
  }
  /// Fills `mask` (vocab_size() entries, or + 1 for the end; see code_constraint) with the ids allowed after
  /// `prefix`. @throws decode_error  when `prefix` itself is not allowed (naming the token and position)
  mask_summary allowed_next(std::span<const token_id> prefix, std::optional<index> horizon, std::optional<index> dims,
                            std::span<bool> mask) const {
    return constraint(horizon, dims).allowed_next(prefix, mask);
  }
  mask_summary allowed_next(std::span<const token_id> prefix, std::optional<index> horizon, std::optional<index> dims,
                            std::span<float> mask) const {
    return constraint(horizon, dims).allowed_next(prefix, mask);
  }
  mask_summary allowed_next(std::span<const token_id> prefix, std::optional<index> horizon, std::optional<index> dims,
                            std::span<std::uint64_t> bits) const {
    return constraint(horizon, dims).allowed_next(prefix, bits);
  }
  /// Whether `code` is a whole chunk with nothing allowed after it (only the end).
  [[nodiscard]] bool is_complete(std::span<const token_id> code, std::optional<index> horizon = std::nullopt,
                                 std::optional<index> dims = std::nullopt) const {
    return constraint(horizon, dims).is_complete(code);
  }
  /// An incremental sampler over an empty code (constraint(horizon, dims).start()).
  [[nodiscard]] constraint_state start_constrained(std::optional<index> horizon = std::nullopt,
                                                   std::optional<index> dims = std::nullopt) const {
    return constraint(horizon, dims).start();
  }

  void save(const std::filesystem::path& path) const { self_->save(path); }

  /// The wrapped tokenizer, if it is a Tok (nullptr otherwise).
  template <class Tok>
  [[nodiscard]] const Tok* get() const noexcept {
    auto* m = dynamic_cast<const model<Tok>*>(self_.get());
    return m != nullptr ? &m->tok : nullptr;
  }

  /// Number of values in a code (tokens, or reals).
  [[nodiscard]] static std::size_t size(const any_code& code) noexcept {
    return std::visit([](const auto& v) { return v.size(); }, code);
  }

 private:
  struct concept_t {
    explicit concept_t(std::string n) : name(std::move(n)) {}
    virtual ~concept_t() = default;
    [[nodiscard]] virtual std::shared_ptr<concept_t> clone() const = 0;
    [[nodiscard]] virtual bool is_discrete() const = 0;
    [[nodiscard]] virtual bool fitted() const = 0;
    [[nodiscard]] virtual index dims() const = 0;
    [[nodiscard]] virtual std::int64_t vocab_size() const = 0;
    [[nodiscard]] virtual index max_length() const = 0;
    virtual void fit(const dataset<double>&, const fit_options&) = 0;
    [[nodiscard]] virtual std::vector<window> windows(const matrix_d&) const = 0;
    [[nodiscard]] virtual std::vector<matrix_d> chunk(const matrix_d&) const = 0;
    [[nodiscard]] virtual any_code encode(const matrix_d&) const = 0;
    [[nodiscard]] virtual result<matrix_d> try_decode(const any_code&, const decode_options&) const = 0;
    [[nodiscard]] virtual decoded decode_with_report(const any_code&, const decode_options&) const = 0;
    [[nodiscard]] virtual matrix_d normalize(const matrix_d&) const = 0;
    [[nodiscard]] virtual index complexity(const matrix_d&) const = 0;
    [[nodiscard]] virtual json to_json() const = 0;
    virtual void save(const std::filesystem::path&) const = 0;
    [[nodiscard]] virtual code_constraint constraint(std::optional<index>, std::optional<index>) const = 0;
    std::string name;
  };

  template <class Tok>
  struct model final : concept_t {
    using value = typename Tok::code_value;
    model(std::string n, Tok t) : concept_t(std::move(n)), tok(std::move(t)) {}
    std::shared_ptr<concept_t> clone() const override { return std::make_shared<model>(*this); }
    bool is_discrete() const override { return std::same_as<value, token_id>; }
    bool fitted() const override { return tok.fitted(); }
    index dims() const override { return tok.dims(); }
    std::int64_t vocab_size() const override {
      if constexpr (DiscreteCodec<typename Tok::codec_type>) return tok.fitted() ? tok.vocab_size() : 0;
      else return 0;
    }
    index max_length() const override { return tok.chunker().max_length(); }
    void fit(const dataset<double>& d, const fit_options& o) override {
      tok.fit(d, o);
      automaton.reset();
    }
    std::vector<window> windows(const matrix_d& e) const override { return tok.windows(e); }
    std::vector<matrix_d> chunk(const matrix_d& e) const override { return tok.chunk(e); }
    any_code encode(const matrix_d& c) const override { return tok.encode(c); }
    result<matrix_d> try_decode(const any_code& code, const decode_options& o) const override {
      const auto* v = std::get_if<std::vector<value>>(&code);
      if (v == nullptr) return wrong_kind();
      return tok.try_decode(*v, o);
    }
    decoded decode_with_report(const any_code& code, const decode_options& o) const override {
      const auto* v = std::get_if<std::vector<value>>(&code);
      if (v == nullptr) {
        result<matrix_d> r = wrong_kind();
        decode_report rep;
        rep.outcome = decode_outcome::failed;
        rep.reason = decode_reason::unusable;
        rep.code_length = size(code);
        rep.message = r.reason();
        return decoded{std::move(r), std::move(rep)};
      }
      return tok.decode_with_report(*v, o);
    }
    failure wrong_kind() const {
      return fail_as(decode_reason::unusable, "any_tokenizer::decode: a ",
                     std::same_as<value, token_id> ? "continuous" : "discrete", " code was given to the ", name,
                     " tokenizer, which expects ", std::same_as<value, token_id> ? "token ids" : "real values");
    }
    matrix_d normalize(const matrix_d& x) const override { return tok.normalizer().normalize(x); }
    index complexity(const matrix_d& c) const override { return tok.complexity(c); }
    json to_json() const override { return tok.to_json(); }
    void save(const std::filesystem::path& p) const override { tok.save(p); }
    code_constraint constraint(std::optional<index> horizon, std::optional<index> dims) const override {
      constexpr std::string_view where = "any_tokenizer::constraint";
      if constexpr (detail::constrainable<Tok>) {
        const symbol_target target = make_symbol_target(tok, horizon, dims, where);
        return code_constraint(automaton.get(tok), target, where);
      } else {
        detail::raise<invalid_input>(where, ": the ", name, " tokenizer has a continuous code; there are no tokens "
                                     "to constrain");
      }
    }
    Tok tok;
    detail::automaton_cache automaton;
  };

  concept_t& own() {  // copy-on-write: copies of an any_tokenizer never see each other's fits
    if (self_.use_count() > 1) self_ = self_->clone();
    return *self_;
  }

  template <class Tok>
  [[nodiscard]] static bool kinds_match(const json& content) {
    const auto kind_of = [&](const char* section) -> std::string {
      if (!content.contains(section) || !content[section].is_object() || !content[section].contains("kind")) return {};
      const auto& k = content[section]["kind"];
      return k.is_string() ? k.get<std::string>() : std::string{};
    };
    return kind_of("normalizer") == Tok::normalizer_type::kind && kind_of("chunker") == Tok::chunker_type::kind &&
           kind_of("transform") == Tok::transform_type::kind && kind_of("quantizer") == Tok::quantizer_type::kind &&
           kind_of("codec") == Tok::codec_type::kind;
  }

  std::shared_ptr<concept_t> self_;
};

inline any_tokenizer any_tokenizer::make(std::string_view paradigm, const paradigm_options& o) {
  if (paradigm == "fast")
    return {"fast", make_fast({.horizon = o.horizon, .stride = o.stride, .scale = o.scale, .vocab_size = o.vocab_size})};
  if (paradigm == "stable-fast") {
    stable_fast_options so;
    so.chunker.initial_length = o.horizon;
    so.chunker.stride = o.stride;
    so.scale = o.scale;
    so.vocab_size = o.vocab_size;
    return {"stable-fast", make_stable_fast(so)};
  }
  if (paradigm == "vq") return {"vq", make_vq({.horizon = o.horizon, .stride = o.stride})};
  if (paradigm == "binning") return {"binning", make_binning({.horizon = o.horizon, .stride = o.stride})};
  if (paradigm == "fourier-flow")
    return {"fourier-flow", make_fourier_flow({.horizon = o.horizon, .stride = o.stride})};
  if (paradigm == "bspline") return {"bspline", make_bspline({.horizon = o.horizon, .stride = o.stride})};
  if (paradigm == "fast-hf")
    return {"fast-hf",
            make_fast_hf({.horizon = o.horizon, .stride = o.stride, .scale = o.scale, .vocab_size = o.vocab_size})};
  std::string known;
  for (const auto n : paradigm_names) known += (known.empty() ? "" : ", ") + std::string(n);
  known += " (or fast-hf, the Hugging Face compatible FAST)";
  detail::raise<invalid_input>("any_tokenizer::make: unknown paradigm '", paradigm, "', expected one of ", known);
}

inline any_tokenizer any_tokenizer::load(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) return {"fast-hf", import_hf(path)};
  const json j = detail::read_json_file(path, "any_tokenizer::load");
  const json content = j.is_object() && j.contains("tokenizer") ? j["tokenizer"] : json::object();
  const auto attempt = [&]<class Tok>(const char* name) -> std::optional<any_tokenizer> {
    if (!kinds_match<Tok>(content)) return std::nullopt;
    return detail::naming_file(path, "any_tokenizer::load", [&] { return any_tokenizer(name, Tok::from_json(j)); });
  };
  if (auto t = attempt.template operator()<fast>("fast")) return *t;
  if (auto t = attempt.template operator()<stable_fast>("stable-fast")) return *t;
  if (auto t = attempt.template operator()<vq>("vq")) return *t;
  if (auto t = attempt.template operator()<binning>("binning")) return *t;
  if (auto t = attempt.template operator()<fourier_flow>("fourier-flow")) return *t;
  if (auto t = attempt.template operator()<bspline_tokenizer>("bspline")) return *t;
  if (auto t = attempt.template operator()<fast_hf>("fast-hf")) return *t;
  detail::raise<format_error>("any_tokenizer::load: '", path.string(),
                              "' is not an acttok tokenizer of a known paradigm (its policy kinds match none)");
}

}  // namespace acttok
