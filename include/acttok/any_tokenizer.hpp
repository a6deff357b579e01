// SPDX-License-Identifier: Apache-2.0
// acttok: a type-erased tokenizer so a program picks the paradigm at run time (the comparison tool does).
#pragma once

#include "acttok/registry/paradigm_list.hpp"
#include "acttok/runtime/constrained.hpp"

#include <concepts>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace acttok {

/// A code of any paradigm: token ids (discrete codecs) or reals (continuous codes).
using any_code = std::variant<std::vector<token_id>, std::vector<double>>;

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

namespace policy {
/// Any tokenizer<...> behind one run-time interface. Copyable (deep copy), const methods are thread-safe like the
/// wrapped tokenizer's. A template only so that a translation unit that never uses it compiles none of it.
template <class = void>
class any_tokenizer {
 public:
  /// Wraps a concrete tokenizer under a paradigm name.
  template <class Tok>
  any_tokenizer(std::string name, Tok tok) : self_(std::make_shared<model<Tok>>(std::move(name), std::move(tok))) {}

  /// One paradigm as the run-time registry knows it (built from its descriptor; see registry/paradigm_list.hpp).
  struct paradigm_entry {
    std::string name;
    std::string summary;
    bool discrete = true;
    std::vector<std::pair<std::string, std::string>> options;  ///< option names with one line of documentation
    json defaults;                                              ///< every option with its default value
    any_tokenizer (*make)(const json& options) = nullptr;
    bool (*matches)(const json& file_content) = nullptr;        ///< the file's policy kinds are this paradigm's
    any_tokenizer (*from_file)(const json& file, const std::filesystem::path& path) = nullptr;
    any_tokenizer (*from_json)(const json& file) = nullptr;  ///< the same, for JSON that came from no file
    any_tokenizer (*load_directory)(const std::filesystem::path& dir) = nullptr;  ///< nullptr: no directory form
  };

  /// Every paradigm: the built-in ones (in the comparison tool's order), then those added by register_paradigm.
  /// Templates only so that a program that never asks instantiates none of the paradigms.
  template <class List = builtin_paradigms>
  [[nodiscard]] static std::vector<paradigm_entry> paradigms();

  /// The paradigm names `make` accepts, in the order of paradigms().
  template <class List = builtin_paradigms>
  [[nodiscard]] static std::vector<std::string> names();

  /// The registry entry of a paradigm. @throws invalid_input for an unknown name (listing the known ones)
  template <class List = builtin_paradigms>
  [[nodiscard]] static paradigm_entry paradigm(std::string_view name);

  /// An unfitted tokenizer of a named paradigm; `options` is a JSON object of that paradigm's option names (the
  /// fields of its *_options struct; absent ones keep their defaults).
  /// @throws invalid_input for an unknown name, an option the paradigm does not have, or a bad value
  template <class List = builtin_paradigms>
  [[nodiscard]] static any_tokenizer make(std::string_view paradigm, const json& options = json::object()) {
    return any_tokenizer::paradigm<List>(paradigm).make(options);
  }

  /// Like make, but `settings` may hold options the paradigm does not have (a front end's settings shared by every
  /// paradigm, e.g. horizon and vocab_size): it takes those among its options and ignores the others.
  /// @throws invalid_input for an unknown name or a bad value
  template <class List = builtin_paradigms>
  [[nodiscard]] static any_tokenizer make_with(std::string_view paradigm, const json& settings) {
    const auto entry = any_tokenizer::paradigm<List>(paradigm);
    json options = json::object();
    for (const auto& [option, doc] : entry.options)
      if (settings.is_object() && settings.contains(option)) options[option] = settings[option];
    return entry.make(options);
  }

  /// Adds a paradigm described like the built-in ones (name, summary, tokenizer_type, options_type, make, fields)
  /// to the run-time registry, so that make, names and load know it. Thread-safe.
  /// @throws invalid_input if a paradigm of that name exists
  template <class P, class List = builtin_paradigms>
  static void register_paradigm();

  /// Loads any acttok tokenizer file, choosing the paradigm from the policy kinds it records, or a directory of a
  /// paradigm that has one (a Hugging Face FAST directory: tokenizer.json + processor_config.json, as "fast-hf").
  /// @throws format_error if the file is damaged or matches no known paradigm
  template <class List = builtin_paradigms>
  [[nodiscard]] static any_tokenizer load(const std::filesystem::path& path);

  /// A tokenizer from the JSON an acttok file holds (what to_json returns): to ship a tokenizer between processes
  /// without a file. @throws format_error if it is damaged or matches no known paradigm
  template <class List = builtin_paradigms>
  [[nodiscard]] static any_tokenizer from_json(const json& file);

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
  /// The consecutive chunks a runtime cuts (tokenizer::tiles).
  [[nodiscard]] std::vector<window> tiles(const matrix_d& episode) const { return self_->tiles(episode); }
  [[nodiscard]] std::vector<matrix_d> chunk(const matrix_d& episode) const { return self_->chunk(episode); }
  [[nodiscard]] any_code encode(const matrix_d& chunk) const { return self_->encode(chunk); }
  /// Encodes many chunks on `threads` workers (0: all); results in input order.
  /// @throws invalid_input for the first chunk (by position) the tokenizer refuses, naming its index
  [[nodiscard]] std::vector<any_code> encode_batch(std::span<const matrix_d> chunks, unsigned threads = 0) const {
    return self_->encode_batch(chunks, threads);
  }
  /// Symbols of a raw chunk that fall outside what the tokenizer was fitted on (the fitted alphabet or bin range);
  /// 0 for paradigms without one. What `symbols = saturate` clamps and `error` refuses.
  [[nodiscard]] index out_of_range_symbols(const matrix_d& chunk) const { return self_->out_of_range_symbols(chunk); }
  [[nodiscard]] result<matrix_d> try_decode(const any_code& code, const decode_options& opt = {}) const {
    return self_->try_decode(code, opt);
  }
  [[nodiscard]] matrix_d decode(const any_code& code, const decode_options& opt = {}) const {
    return try_decode(code, opt).value();
  }
  /// Decodes many codes on `threads` workers (0: all); each result says why its code failed, if it did.
  [[nodiscard]] std::vector<result<matrix_d>> try_decode_batch(std::span<const any_code> codes,
                                                               const decode_options& opt = {},
                                                               unsigned threads = 0) const {
    std::vector<std::optional<result<matrix_d>>> tmp(codes.size());
    detail::parallel_for(codes.size(), threads, [&](std::size_t i) { tmp[i].emplace(try_decode(codes[i], opt)); });
    std::vector<result<matrix_d>> out;
    out.reserve(codes.size());
    for (auto& r : tmp) out.push_back(std::move(*r));
    return out;
  }
  /// try_decode_batch, throwing decode_error for the first bad code (by position).
  [[nodiscard]] std::vector<matrix_d> decode_batch(std::span<const any_code> codes, const decode_options& opt = {},
                                                   unsigned threads = 0) const {
    auto results = try_decode_batch(codes, opt, threads);
    std::vector<matrix_d> out;
    out.reserve(results.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (!results[i]) detail::raise<decode_error>("any_tokenizer::decode_batch: code ", i, ": ", results[i].reason());
      out.push_back(std::move(results[i]).value());
    }
    return out;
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
  /// try_decode and what happened (tokenizer::decode_with_report).
  [[nodiscard]] decoded decode_with_report(const any_code& code, const decode_options& opt = {}) const {
    return self_->decode_with_report(code, opt);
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
    [[nodiscard]] virtual std::vector<window> tiles(const matrix_d&) const = 0;
    [[nodiscard]] virtual std::vector<matrix_d> chunk(const matrix_d&) const = 0;
    [[nodiscard]] virtual any_code encode(const matrix_d&) const = 0;
    [[nodiscard]] virtual std::vector<any_code> encode_batch(std::span<const matrix_d>, unsigned) const = 0;
    [[nodiscard]] virtual index out_of_range_symbols(const matrix_d&) const = 0;
    [[nodiscard]] virtual result<matrix_d> try_decode(const any_code&, const decode_options&) const = 0;
    [[nodiscard]] virtual decoded decode_with_report(const any_code&, const decode_options&) const = 0;
    [[nodiscard]] virtual code_constraint constraint(std::optional<index>, std::optional<index>) const = 0;
    [[nodiscard]] virtual matrix_d normalize(const matrix_d&) const = 0;
    [[nodiscard]] virtual index complexity(const matrix_d&) const = 0;
    [[nodiscard]] virtual json to_json() const = 0;
    virtual void save(const std::filesystem::path&) const = 0;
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
    std::vector<window> tiles(const matrix_d& e) const override { return tok.tiles(e); }
    std::vector<matrix_d> chunk(const matrix_d& e) const override { return tok.chunk(e); }
    any_code encode(const matrix_d& c) const override { return tok.encode(c); }
    std::vector<any_code> encode_batch(std::span<const matrix_d> chunks, unsigned threads) const override {
      std::vector<any_code> out(chunks.size());
      std::vector<std::string> errors(chunks.size());
      detail::parallel_for(chunks.size(), threads, [&](std::size_t i) {
        try {
          out[i] = tok.encode(chunks[i]);
        } catch (const invalid_input& e) {
          errors[i] = e.what();
        }
      });
      for (std::size_t i = 0; i < errors.size(); ++i)  // the first refused chunk, by position
        if (!errors[i].empty()) detail::raise<invalid_input>("any_tokenizer::encode_batch: chunk ", i, ": ", errors[i]);
      return out;
    }
    index out_of_range_symbols(const matrix_d& chunk) const override { return tok.out_of_range_symbols(chunk); }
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
        rep.code_length = std::visit([](const auto& c) { return c.size(); }, code);
        rep.message = r.reason();
        return decoded{std::move(r), std::move(rep)};
      }
      return tok.decode_with_report(*v, o);
    }
    failure wrong_kind() const {
      return fail_as(decode_reason::unusable, "any_tokenizer::decode: a ",
                     std::same_as<value, token_id> ? "continuous" : "discrete", " code was given to the ",
                     this->name, " tokenizer, which expects ",
                     std::same_as<value, token_id> ? "token ids" : "real values");
    }
    code_constraint constraint(std::optional<index> horizon, std::optional<index> dims) const override {
      constexpr std::string_view where = "any_tokenizer::constraint";
      if constexpr (detail::constrainable<Tok>) {
        const symbol_target target = make_symbol_target(tok, horizon, dims, where);
        return code_constraint(automaton.get(tok), target, where);
      } else {
        detail::raise<invalid_input>(where, ": the ", this->name,
                                     " tokenizer has a continuous code; there are no tokens "
                                     "to constrain");
      }
    }
    matrix_d normalize(const matrix_d& x) const override { return tok.normalizer().normalize(x); }
    index complexity(const matrix_d& c) const override { return tok.complexity(c); }
    json to_json() const override { return tok.to_json(); }
    void save(const std::filesystem::path& p) const override { tok.save(p); }
    Tok tok;
    detail::automaton_cache automaton;
  };

  concept_t& own() {  // copy-on-write: copies of an any_tokenizer never see each other's fits
    if (self_.use_count() > 1) self_ = self_->clone();
    return *self_;
  }

  std::shared_ptr<concept_t> self_;
};
}  // namespace policy
using any_tokenizer = policy::any_tokenizer<>;

namespace detail {

/// The paradigms added at run time by any_tokenizer::register_paradigm (the built-in ones come from the list).
template <class = void>
struct registered_paradigms_of {
  std::mutex mutex;
  std::vector<any_tokenizer::paradigm_entry> entries;
};
template <class = void>
[[nodiscard]] inline registered_paradigms_of<>& user_paradigms() {
  static registered_paradigms_of<> table;
  return table;
}

template <class P>
[[nodiscard]] bool kinds_match(const json& content) {
  using Tok = typename P::tokenizer_type;
  const auto kind_of = [&](const char* section) -> std::string {
    if (!content.is_object() || !content.contains(section) || !content[section].is_object() ||
        !content[section].contains("kind"))
      return {};
    const auto& k = content[section]["kind"];
    return k.is_string() ? k.get<std::string>() : std::string{};
  };
  return kind_of("normalizer") == Tok::normalizer_type::kind && kind_of("chunker") == Tok::chunker_type::kind &&
         kind_of("transform") == Tok::transform_type::kind && kind_of("quantizer") == Tok::quantizer_type::kind &&
         kind_of("codec") == Tok::codec_type::kind;
}

/// Stands for the built-in paradigm P in the parts of the explicit-instantiation mode that do not compile it
/// (ACTTOK_INSTANTIATE_PARADIGMS_PART): its entry is empty, and each part has one of its own.
template <class P, int Part>
struct outside_part {};

template <class P>
inline constexpr bool is_outside_part = false;
template <class P, int Part>
inline constexpr bool is_outside_part<outside_part<P, Part>> = true;

/// The position of P in a paradigm_list.
template <class P, class... L>
[[nodiscard]] consteval int index_in(paradigm_list<L...>) {
  int i = 0;
  (void)((std::same_as<P, L> ? true : (++i, false)) || ...);
  return i;
}

/// P in part `Part` of `Parts` (round robin over builtin_paradigms), outside_part<P, Part> in the other parts.
template <class P, int Part, int Parts>
using in_part = std::conditional_t<index_in<P>(builtin_paradigms{}) % Parts == Part, P, outside_part<P, Part>>;

/// The Tag of P's tokenizer class in part `Part` of `Parts`: void (the tokenizer itself) where P is compiled,
/// outside_part<P, Part> (an empty class, below) elsewhere.
template <class P, int Part, int Parts>
using tokenizer_tag_in_part = std::conditional_t<std::same_as<in_part<P, Part, Parts>, P>, void, outside_part<P, Part>>;

/// The registry's list in part `Part`: every built-in paradigm in part 0, none (a list of each part's own) after it.
template <int Part>
struct empty_part : paradigm_list<> {};
template <int Part>
using registry_in_part = std::conditional_t<Part == 0, builtin_paradigms, empty_part<Part>>;

template <class P>
[[nodiscard]] any_tokenizer::paradigm_entry make_entry() {
  using Tok = typename P::tokenizer_type;
  using options = paradigm_option_set<P>;
  any_tokenizer::paradigm_entry e;
  e.name = std::string(P::name);
  e.summary = std::string(P::summary);
  e.discrete = std::same_as<typename Tok::code_value, token_id>;
  e.options = options::documented();
  e.defaults = options::to_json(typename P::options_type{});
  e.make = [](const json& o) {
    return any_tokenizer(std::string(P::name), P::make(options::from_json(o, "any_tokenizer::make")));
  };
  e.matches = &kinds_match<P>;
  e.from_file = [](const json& file, const std::filesystem::path& path) {
    return naming_file(path, "any_tokenizer::load",
                       [&] { return any_tokenizer(std::string(P::name), Tok::from_json(file)); });
  };
  e.from_json = [](const json& file) { return any_tokenizer(std::string(P::name), Tok::from_json(file)); };
  if constexpr (requires(const std::filesystem::path& dir) { P::load_directory(dir); })
    e.load_directory = [](const std::filesystem::path& dir) {
      return any_tokenizer(std::string(P::name), P::load_directory(dir));
    };
  return e;
}

/// The registry entry of descriptor P (empty for an outside_part).
template <class P>
[[nodiscard]] any_tokenizer::paradigm_entry entry_of() {
  if constexpr (is_outside_part<P>) {
    return {};
  } else {
    return make_entry<P>();
  }
}

/// The entry whose policy kinds the file's "tokenizer" object names, or nullptr.
template <class Entries>
[[nodiscard]] const auto* paradigm_of_file(const Entries& entries, const json& file) {
  const json content = file.is_object() && file.contains("tokenizer") ? file["tokenizer"] : json::object();
  for (const auto& e : entries)
    if (e.matches(content)) return &e;
  return static_cast<decltype(&entries.front())>(nullptr);
}

template <class... P>
[[nodiscard]] std::vector<any_tokenizer::paradigm_entry> entries_of(paradigm_list<P...>) {
  return {entry_of<P>()...};
}

}  // namespace detail

template <class V>
template <class List>
std::vector<typename policy::any_tokenizer<V>::paradigm_entry> policy::any_tokenizer<V>::paradigms() {
  static const std::vector<paradigm_entry> builtin = detail::entries_of(List{});
  std::vector<paradigm_entry> all = builtin;
  auto& user = detail::user_paradigms();
  const std::scoped_lock lock(user.mutex);
  all.insert(all.end(), user.entries.begin(), user.entries.end());
  return all;
}

template <class V>
template <class List>
std::vector<std::string> policy::any_tokenizer<V>::names() {
  std::vector<std::string> out;
  for (auto& e : paradigms<List>()) out.push_back(std::move(e.name));
  return out;
}

template <class V>
template <class List>
typename policy::any_tokenizer<V>::paradigm_entry policy::any_tokenizer<V>::paradigm(
    std::string_view name) {
  auto all = paradigms<List>();
  std::string known;
  for (auto& e : all) {
    if (e.name == name) return std::move(e);
    known += (known.empty() ? "" : ", ") + e.name;
  }
  detail::raise<invalid_input>("any_tokenizer: unknown paradigm '", name, "', expected one of ", known);
}

template <class V>
template <class P, class List>
void policy::any_tokenizer<V>::register_paradigm() {
  auto entry = detail::entry_of<P>();
  for (const auto& e : paradigms<List>())
    if (e.name == entry.name)
      detail::raise<invalid_input>("any_tokenizer::register_paradigm: a paradigm named '", entry.name,
                                   "' is already registered");
  auto& user = detail::user_paradigms();
  const std::scoped_lock lock(user.mutex);
  user.entries.push_back(std::move(entry));
}

template <class V>
template <class List>
policy::any_tokenizer<V> policy::any_tokenizer<V>::load(const std::filesystem::path& path) {
  const auto all = paradigms<List>();
  if (std::filesystem::is_directory(path)) {
    for (const auto& e : all)
      if (e.load_directory != nullptr) return e.load_directory(path);
    detail::raise<format_error>("any_tokenizer::load: '", path.string(),
                                "' is a directory, and no paradigm reads directories");
  }
  const json j = detail::read_json_file(path, "any_tokenizer::load");
  if (const auto* e = detail::paradigm_of_file(all, j)) return e->from_file(j, path);
  detail::raise<format_error>("any_tokenizer::load: '", path.string(),
                              "' is not an acttok tokenizer of a known paradigm (its policy kinds match none)");
}

template <class V>
template <class List>
policy::any_tokenizer<V> policy::any_tokenizer<V>::from_json(const json& file) {
  const auto all = paradigms<List>();
  if (const auto* e = detail::paradigm_of_file(all, file)) return e->from_json(file);
  detail::raise<format_error>("any_tokenizer::from_json: not an acttok tokenizer of a known paradigm (its policy "
                              "kinds match none)");
}

/// Stands for the built-in paradigm P's tokenizer class in the parts of the explicit-instantiation mode that do not
/// compile it: an explicit instantiation of it compiles nothing.
template <Normalizer N, Chunker K, Transform T, Quantizer Q, Codec C, class P, int Part>
class tokenizer<N, K, T, Q, C, detail::outside_part<P, Part>> {};

}  // namespace acttok

// The opt-in explicit-instantiation mode (acttok/extern_templates.hpp): with ACTTOK_EXTERN_TEMPLATES, the built-in
// registry and each built-in paradigm's entry behind it are compiled only by the translation units that write
// ACTTOK_INSTANTIATE_PARADIGMS() or its parts, whichever acttok header a translation unit includes (the tokenizer
// classes are declared beside their aliases, ACTTOK_DETAIL_EXTERN_TOKENIZER).
#ifdef ACTTOK_EXTERN_TEMPLATES
extern template std::vector<acttok::any_tokenizer::paradigm_entry>
acttok::any_tokenizer::paradigms<acttok::builtin_paradigms>();
#define ACTTOK_DETAIL_EXTERN_ENTRY(P, ...) \
  extern template acttok::any_tokenizer::paradigm_entry acttok::detail::entry_of<acttok::P>();
ACTTOK_BUILTIN_PARADIGMS(ACTTOK_DETAIL_EXTERN_ENTRY, )
#undef ACTTOK_DETAIL_EXTERN_ENTRY
#endif
