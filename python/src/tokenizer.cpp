// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: acttok.Tokenizer, any_tokenizer behind Python calls. Batch calls release the GIL and run
// on the library's thread pool; chunks are read in place when their rows are contiguous.
#include "arrays.hpp"

#include <acttok/any_tokenizer.hpp>
#include <acttok/compare/engine.hpp>
#include <acttok/compare/sweep.hpp>
#include <acttok/io/labeled_dataset.hpp>
#include <acttok/core/parallel.hpp>
#include <acttok/hf.hpp>

#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

namespace acttok::python {
namespace {

using ids = std::vector<token_id>;
using reals = std::vector<double>;

// ---- codes: Python ↔ C++ ------------------------------------------------------------------------------------------

nb::object code_to_python(any_code&& code) {
  if (auto* t = std::get_if<ids>(&code)) {
    PyObject* list = PyList_New(static_cast<Py_ssize_t>(t->size()));
    if (list == nullptr) throw nb::python_error();
    for (std::size_t i = 0; i < t->size(); ++i) PyList_SET_ITEM(list, static_cast<Py_ssize_t>(i), PyLong_FromLong((*t)[i]));
    return nb::steal(list);
  }
  return vector_to_numpy(std::move(std::get<reals>(code)));
}

nb::list codes_to_python(std::vector<any_code>&& codes) {
  nb::list out;
  for (auto& c : codes) out.append(code_to_python(std::move(c)));
  return out;
}

token_id checked_id(long long v, std::size_t i, std::string_view where) {
  if (v < std::numeric_limits<token_id>::min() || v > std::numeric_limits<token_id>::max())
    detail::raise<decode_error>(where, ": token id ", v, " at position ", i, " is outside the int32 range of token ids");
  return static_cast<token_id>(v);
}

template <class T>
void append_ids(const any_array& a, ids& out, std::string_view where) {
  const auto* p = static_cast<const T*>(a.data());
  for (std::size_t i = 0; i < a.shape(0); ++i)
    out.push_back(checked_id(static_cast<long long>(p[static_cast<std::ptrdiff_t>(i) * a.stride(0)]), i, where));
}

/// One code from Python: a list of ints or an integer array (token ids), or a float array or list (reals).
any_code code_from_python(nb::handle obj, bool discrete, std::string_view where) {
  if (discrete && PyList_Check(obj.ptr())) {  // the common case, read without NumPy
    const Py_ssize_t n = PyList_GET_SIZE(obj.ptr());
    ids out(static_cast<std::size_t>(n));
    for (Py_ssize_t i = 0; i < n; ++i) {
      PyObject* item = PyList_GET_ITEM(obj.ptr(), i);
      const long long v = PyLong_AsLongLong(item);
      if (v == -1 && PyErr_Occurred()) {
        const bool overflow = PyErr_ExceptionMatches(PyExc_OverflowError) != 0;
        PyErr_Clear();
        if (overflow)
          detail::raise<decode_error>(where, ": token id ", nb::str(nb::handle(item)).c_str(), " at position ", i,
                                      " is outside the int32 range of token ids");
        detail::raise<decode_error>(where, ": the item at position ", i, " is a ",
                                    nb::type_name(nb::handle(item).type()).c_str(), ", expected an integer token id");
      }
      out[static_cast<std::size_t>(i)] = checked_id(v, static_cast<std::size_t>(i), where);
    }
    return out;
  }
  const any_array a = as_array(obj, where);
  if (a.ndim() != 1) detail::raise<decode_error>(where, ": a code is 1-D, got a ", a.ndim(), "-D array");
  if (!discrete) {
    if (a.dtype() != nb::dtype<double>() && a.dtype() != nb::dtype<float>())
      detail::raise<decode_error>(where, ": this tokenizer's codes are real values (float64), got an array of ",
                                  a.dtype().bits, "-bit integers");
    reals out(a.shape(0));
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto at = static_cast<std::ptrdiff_t>(i) * a.stride(0);
      out[i] = a.dtype() == nb::dtype<float>() ? static_cast<const float*>(a.data())[at]
                                               : static_cast<const double*>(a.data())[at];
    }
    return out;
  }
  ids out;
  out.reserve(a.shape(0));
  const auto dt = a.dtype();
  if (dt == nb::dtype<std::int64_t>()) append_ids<std::int64_t>(a, out, where);
  else if (dt == nb::dtype<std::int32_t>()) append_ids<std::int32_t>(a, out, where);
  else if (dt == nb::dtype<std::uint32_t>()) append_ids<std::uint32_t>(a, out, where);
  else if (dt == nb::dtype<std::uint64_t>()) append_ids<std::uint64_t>(a, out, where);
  else if (dt == nb::dtype<std::int16_t>()) append_ids<std::int16_t>(a, out, where);
  else if (dt == nb::dtype<std::uint16_t>()) append_ids<std::uint16_t>(a, out, where);
  else if (dt == nb::dtype<std::int8_t>()) append_ids<std::int8_t>(a, out, where);
  else if (dt == nb::dtype<std::uint8_t>()) append_ids<std::uint8_t>(a, out, where);
  else
    detail::raise<decode_error>(where, ": token ids must be integers, got an array of dtype code ",
                                static_cast<int>(dt.code), " with ", dt.bits, " bits");
  return out;
}

std::vector<any_code> codes_from_python(nb::handle obj, bool discrete, std::string_view where) {
  std::vector<any_code> out;
  if (PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr())) {
    const auto n = nb::len(obj);
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      out.push_back(code_from_python(obj[i], discrete, std::string(where) + ": code " + std::to_string(i)));
    return out;
  }
  const any_array a = as_array(obj, where);  // a (B, L) array: B codes of length L
  if (a.ndim() != 2) detail::raise<decode_error>(where, ": expected a list of codes or a (B, L) array, got a ", a.ndim(), "-D array");
  nb::object np = nb::module_::import_("numpy");
  nb::object rows = np.attr("asarray")(nb::borrow(obj));
  for (std::size_t i = 0; i < a.shape(0); ++i)
    out.push_back(code_from_python(rows[nb::int_(i)], discrete, std::string(where) + ": code " + std::to_string(i)));
  return out;
}

// ---- options --------------------------------------------------------------------------------------------------

decode_mode mode_of(const std::string& mode) {
  if (mode == "strict") return decode_mode::strict;
  if (mode == "reference") return decode_mode::reference;
  if (mode == "relaxed") return decode_mode::relaxed;
  detail::raise<invalid_input>("decode: mode '", mode, "' is unknown, expected strict, reference or relaxed");
}

std::optional<index> positive(std::optional<index> v, const char* name) {
  if (v && *v < 1) detail::raise<invalid_input>("decode: ", name, " is ", *v, ", expected >= 1 (or None)");
  return v;
}

decode_options options_of(std::optional<index> time_horizon, std::optional<index> action_dim,
                          std::optional<index> render_length, const std::string& mode) {
  decode_options o;
  o.horizon = positive(time_horizon, "time_horizon");
  o.dims = positive(action_dim, "action_dim");
  o.render_length = positive(render_length, "render_length");
  o.mode = mode_of(mode);
  return o;
}

// ---- encoding -------------------------------------------------------------------------------------------------

/// One chunk, in place. An imported or fitted Hugging Face FAST keeps float32 chunks in float32 through the DCT and
/// the rounding, as the reference does; the other paradigms work in float64.
any_code encode_view(const any_tokenizer& tok, const real_view& v) {
  if (const auto* hf = tok.get<fast_hf>()) return v.visit([&](const auto& m) { return any_code(hf->encode(m)); });
  return tok.encode(v.to_matrix());
}

std::vector<any_code> encode_views(const any_tokenizer& tok, const std::vector<real_view>& views, unsigned threads) {
  nb::gil_scoped_release nogil;
  if (tok.get<fast_hf>() == nullptr) {
    std::vector<matrix_d> chunks(views.size());
    detail::parallel_for(views.size(), threads, [&](std::size_t i) { chunks[i] = views[i].to_matrix(); });
    return tok.encode_batch(chunks, threads);
  }
  std::vector<any_code> out(views.size());
  std::vector<std::optional<std::string>> errors(views.size());
  detail::parallel_for(views.size(), threads, [&](std::size_t i) {
    try {
      out[i] = encode_view(tok, views[i]);
    } catch (const invalid_input& e) {
      errors[i] = e.what();
    }
  });
  for (std::size_t i = 0; i < errors.size(); ++i)
    if (errors[i]) detail::raise<invalid_input>("any_tokenizer::encode_batch: chunk ", i, ": ", *errors[i]);
  return out;
}

std::vector<any_code> encode_batch(const any_tokenizer& tok, nb::handle chunks, unsigned threads) {
  std::vector<any_array> owners;
  const auto views = views_of_batch(chunks, "Tokenizer.encode_batch", owners);
  return encode_views(tok, views, threads);
}

nb::tuple encode_padded(const any_tokenizer& tok, nb::handle chunks, token_id pad_id, unsigned threads) {
  if (!tok.is_discrete())
    detail::raise<invalid_input>("Tokenizer.encode_padded: the ", tok.name(), " tokenizer's codes are real values; use encode_batch");
  const auto codes = encode_batch(tok, chunks, threads);
  std::size_t longest = 0;
  for (const auto& c : codes) longest = std::max(longest, any_tokenizer::size(c));
  std::vector<token_id> table(codes.size() * longest, pad_id);
  std::vector<std::int64_t> lengths(codes.size());
  for (std::size_t i = 0; i < codes.size(); ++i) {
    const auto& c = std::get<ids>(codes[i]);
    std::copy(c.begin(), c.end(), table.begin() + static_cast<std::ptrdiff_t>(i * longest));
    lengths[i] = static_cast<std::int64_t>(c.size());
  }
  nb::object flat = vector_to_numpy(std::move(table));
  return nb::make_tuple(flat.attr("reshape")(codes.size(), longest), vector_to_numpy(std::move(lengths)));
}

// ---- decoding -------------------------------------------------------------------------------------------------

nb::object decoded_batch(std::vector<matrix_d>&& out) {
  bool same = true;
  for (const auto& m : out) same = same && m.rows() == out[0].rows() && m.cols() == out[0].cols();
  if (same) return stack_to_numpy(out);
  nb::list list;  // variable-length chunks (Stable-FAST): one array each
  for (auto& m : out) list.append(to_numpy(std::move(m)));
  return list;
}

nb::object decode_codes(const any_tokenizer& tok, std::vector<any_code>&& codes, const decode_options& opt, unsigned threads) {
  std::vector<matrix_d> out;
  {
    nb::gil_scoped_release nogil;
    out = tok.decode_batch(codes, opt, threads);
  }
  return decoded_batch(std::move(out));
}

nb::list try_decode_codes(const any_tokenizer& tok, std::vector<any_code>&& codes, const decode_options& opt,
                          unsigned threads) {
  std::vector<result<matrix_d>> results;
  {
    nb::gil_scoped_release nogil;
    results = tok.try_decode_batch(codes, opt, threads);
  }
  nb::list list;
  for (auto& r : results) {
    if (r) list.append(nb::make_tuple(to_numpy(std::move(r).value()), nb::none()));
    else list.append(nb::make_tuple(nb::none(), r.reason()));
  }
  return list;
}

std::vector<any_code> unpad(const any_tokenizer& tok, nb::handle ids_obj, nb::handle lengths_obj) {
  constexpr const char* where = "Tokenizer.decode_padded";
  const any_array table = as_array(ids_obj, where);
  const any_array lengths = as_array(lengths_obj, where);
  if (table.ndim() != 2 || lengths.ndim() != 1 || lengths.shape(0) != table.shape(0))
    detail::raise<decode_error>(where, ": expected ids (B, L) and lengths (B,), got ", table.ndim(), "-D ids and ",
                                lengths.ndim(), "-D lengths");
  const auto all = codes_from_python(ids_obj, tok.is_discrete(), where);
  ids lens;
  append_ids<std::int64_t>(nb::cast<any_array>(nb::module_::import_("numpy").attr("asarray")(nb::borrow(lengths_obj), "int64")), lens, where);
  std::vector<any_code> out;
  out.reserve(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    auto c = std::get<ids>(all[i]);
    if (lens[i] < 0 || static_cast<std::size_t>(lens[i]) > c.size())
      detail::raise<decode_error>(where, ": length ", lens[i], " of code ", i, " is outside [0, ", c.size(), "]");
    c.resize(static_cast<std::size_t>(lens[i]));
    out.emplace_back(std::move(c));
  }
  return out;
}

// ---- files and pickling ---------------------------------------------------------------------------------------

/// A pickled state: the tokenizer's JSON text, parsed as untrusted text (depth limit) and read like a file.
any_tokenizer from_json_text(const std::string& text) {
  constexpr std::string_view where = "acttok.Tokenizer.__setstate__";
  json j;
  try {
    j = detail::parse_json(text, where);
  } catch (const json::exception& e) {
    detail::raise<format_error>(where, ": the state is not valid JSON: ", e.what());
  }
  return any_tokenizer::from_json(j);
}

/// acttok.compare's `sweep`, as the Python side passes it: a list whose entries are {"option": name, "values": [...]}
/// (a dict's items, in its order) or "option=v1,v2" texts like the tool's --sweep.
std::vector<sweep_axis> sweep_axes_of(const nlohmann::json& value) {
  constexpr const char* where = "acttok.compare";
  if (!value.is_array())
    detail::raise<invalid_input>(where, ": sweep is ", value.dump(),
                                 ", expected a dict of option -> values or a list of 'option=v1,v2' texts");
  std::vector<sweep_axis> axes;
  for (const auto& entry : value) {
    if (entry.is_string()) {
      axes.push_back(parse_sweep_axis(entry.get<std::string>()));
      continue;
    }
    if (!entry.is_object() || !entry.contains("option") || !entry["option"].is_string() || !entry.contains("values"))
      detail::raise<invalid_input>(where, ": sweep entry ", entry.dump(), " is not an 'option=v1,v2' text");
    const std::string option = entry["option"].get<std::string>();
    const auto& values = entry["values"];
    if (!values.is_array() || values.empty())
      detail::raise<invalid_input>(where, ": sweep['", option, "'] is ", values.dump(), ", expected a non-empty list");
    sweep_axis a{option, {}};
    for (const auto& v : values) {
      for (const auto& seen : a.values)
        if (seen == v) detail::raise<invalid_input>(where, ": sweep['", option, "'] lists ", v.dump(), " twice");
      a.values.push_back(v);
    }
    axes.push_back(std::move(a));
  }
  return axes;
}

/// acttok.compare's keyword arguments: the fields of comparison_settings by name, and the sweep.
comparison_settings comparison_settings_of(const nlohmann::json& j, std::vector<sweep_axis>& axes) {
  comparison_settings s;
  constexpr const char* where = "acttok.compare";
  for (const auto& [key, value] : j.items()) {
    if (key == "sweep") {
      if (!value.is_null()) axes = sweep_axes_of(value);
    } else if (key == "token_budget") {
      detail::read_option(value, s.token_budget, where, key);
    } else if (key == "rate_hz") {
      detail::read_option(value, s.rate_hz, where, key);
    } else if (key == "paradigms") {
      if (!value.is_array()) detail::raise<invalid_input>(where, ": paradigms must be a list of names");
      for (const auto& n : value) {
        if (!n.is_string()) detail::raise<invalid_input>(where, ": paradigm ", n.dump(), " is not a name");
        s.paradigms.push_back(n.get<std::string>());
      }
    } else if (key == "horizon") {
      detail::read_option(value, s.horizon, where, key);
    } else if (key == "stride") {
      detail::read_option(value, s.stride, where, key);
    } else if (key == "holdout") {
      detail::read_option(value, s.holdout, where, key);
    } else if (key == "vocab_size") {
      detail::read_option(value, s.vocab_size, where, key);
    } else if (key == "scale") {
      detail::read_option(value, s.scale, where, key);
    } else if (key == "saturate") {
      detail::read_option(value, s.saturate, where, key);
    } else if (key == "threads") {
      detail::read_option(value, s.threads, where, key);
    } else if (key == "timing_threads") {
      detail::read_option(value, s.timing_threads, where, key);
    } else if (key == "min_time") {
      detail::read_option(value, s.min_time, where, key);
    } else {
      detail::raise<invalid_input>(where, ": unknown setting '", key, "', expected paradigms, horizon, stride, "
                                   "holdout, vocab_size, scale, saturate, threads, timing_threads, min_time, sweep, "
                                   "token_budget or rate_hz");
    }
  }
  return s;
}

/// Windows as a list of (start, length) tuples.
nb::list window_tuples(const std::vector<window>& windows) {
  nb::list out;
  for (const window& w : windows) out.append(nb::make_tuple(w.start, w.length));
  return out;
}

void fit_tokenizer(any_tokenizer& tok, nb::handle episodes, unsigned threads) {
  auto data = matrices_of_list(episodes, "Tokenizer.fit");
  nb::gil_scoped_release nogil;
  tok.fit(data, fit_options{threads});
}

}  // namespace

void bind_tokenizer(nb::module_& m) {
  using nb::arg;
  nb::class_<any_tokenizer> cls(m, "Tokenizer",
                                "A tokenizer of any paradigm (acttok::any_tokenizer). Build one with acttok.fit, "
                                "acttok.make or acttok.load.");
  cls.def_prop_ro("paradigm", &any_tokenizer::name, "The paradigm's name (fast, stable-fast, vq, ...).")
      .def_prop_ro("vocab_size", &any_tokenizer::vocab_size, "Distinct token ids (0 for continuous codes).")
      .def_prop_ro("dims", &any_tokenizer::dims, "Action dimension D (0: any, for an imported Hugging Face FAST).")
      .def_prop_ro("fitted", &any_tokenizer::fitted)
      .def_prop_ro("is_discrete", &any_tokenizer::is_discrete, "Whether codes are token ids (else float64 arrays).")
      .def_prop_ro("max_length", &any_tokenizer::max_length, "Longest chunk the chunker produces (H when fixed).")
      .def("fit", &fit_tokenizer, arg("episodes"), arg("threads") = 0,
           "Fits on a list of (N_i, D) episodes (float32 or float64), in place.")
      .def(
          "encode",
          [](const any_tokenizer& tok, nb::handle chunk) {
            const any_array a = as_array(chunk, "Tokenizer.encode");
            check_real(a, 2, "Tokenizer.encode");
            return code_to_python(encode_view(tok, view_2d(a)));
          },
          arg("chunk"), "One (H, D) chunk → list[int] token ids (or a float64 array for continuous codes).")
      .def(
          "encode_batch",
          [](const any_tokenizer& tok, nb::handle chunks, unsigned threads) {
            return codes_to_python(encode_batch(tok, chunks, threads));
          },
          arg("chunks"), arg("threads") = 0, "A (B, H, D) array or a list of (H, D) arrays → list of codes.")
      .def("encode_padded", &encode_padded, arg("chunks"), arg("pad_id") = 0, arg("threads") = 0,
           "Codes as (ids (B, L) int32 padded with pad_id, lengths (B,) int64).")
      .def(
          "decode",
          [](const any_tokenizer& tok, nb::handle code, std::optional<index> time_horizon,
             std::optional<index> action_dim, std::optional<index> render_length, const std::string& mode) {
            const auto opt = options_of(time_horizon, action_dim, render_length, mode);
            return to_numpy(tok.decode(code_from_python(code, tok.is_discrete(), "Tokenizer.decode"), opt));
          },
          arg("code"), arg("time_horizon") = nb::none(), arg("action_dim") = nb::none(),
          arg("render_length") = nb::none(), arg("mode") = "strict",
          "One code → (H, D) float64 actions. @raises DecodeError with the reason.")
      .def(
          "try_decode",
          [](const any_tokenizer& tok, nb::handle code, std::optional<index> time_horizon,
             std::optional<index> action_dim, std::optional<index> render_length, const std::string& mode) {
            const auto opt = options_of(time_horizon, action_dim, render_length, mode);
            auto r = tok.try_decode(code_from_python(code, tok.is_discrete(), "Tokenizer.try_decode"), opt);
            if (r) return nb::make_tuple(to_numpy(std::move(r).value()), nb::none());
            return nb::make_tuple(nb::none(), r.reason());
          },
          arg("code"), arg("time_horizon") = nb::none(), arg("action_dim") = nb::none(),
          arg("render_length") = nb::none(), arg("mode") = "strict",
          "(actions, None), or (None, reason) for a code that cannot become actions.")
      .def(
          "decode_batch",
          [](const any_tokenizer& tok, nb::handle codes, std::optional<index> time_horizon,
             std::optional<index> action_dim, std::optional<index> render_length, const std::string& mode,
             unsigned threads) {
            const auto opt = options_of(time_horizon, action_dim, render_length, mode);
            return decode_codes(tok, codes_from_python(codes, tok.is_discrete(), "Tokenizer.decode_batch"), opt, threads);
          },
          arg("codes"), arg("time_horizon") = nb::none(), arg("action_dim") = nb::none(),
          arg("render_length") = nb::none(), arg("mode") = "strict", arg("threads") = 0,
          "Codes → a (B, H, D) float64 array (a list of arrays when the lengths differ).")
      .def(
          "try_decode_batch",
          [](const any_tokenizer& tok, nb::handle codes, std::optional<index> time_horizon,
             std::optional<index> action_dim, std::optional<index> render_length, const std::string& mode,
             unsigned threads) {
            const auto opt = options_of(time_horizon, action_dim, render_length, mode);
            return try_decode_codes(tok, codes_from_python(codes, tok.is_discrete(), "Tokenizer.try_decode_batch"),
                                    opt, threads);
          },
          arg("codes"), arg("time_horizon") = nb::none(), arg("action_dim") = nb::none(),
          arg("render_length") = nb::none(), arg("mode") = "strict", arg("threads") = 0,
          "A list of (actions, None) or (None, reason), one per code.")
      .def(
          "decode_padded",
          [](const any_tokenizer& tok, nb::handle table, nb::handle lengths, std::optional<index> time_horizon,
             std::optional<index> action_dim, std::optional<index> render_length, const std::string& mode,
             unsigned threads) {
            const auto opt = options_of(time_horizon, action_dim, render_length, mode);
            return decode_codes(tok, unpad(tok, table, lengths), opt, threads);
          },
          arg("ids"), arg("lengths"), arg("time_horizon") = nb::none(), arg("action_dim") = nb::none(),
          arg("render_length") = nb::none(), arg("mode") = "strict", arg("threads") = 0,
          "decode_batch of encode_padded's (ids, lengths).")
      .def(
          "windows",
          [](const any_tokenizer& tok, nb::handle episode) {
            return window_tuples(tok.windows(matrix_of(episode, "Tokenizer.windows")));
          },
          arg("episode"), "The (start, length) windows the chunker cuts from a raw (N, D) episode (measured normalized).")
      .def(
          "tiles",
          [](const any_tokenizer& tok, nb::handle episode) {
            return window_tuples(tok.tiles(matrix_of(episode, "Tokenizer.tiles")));
          },
          arg("episode"),
          "The consecutive (start, length) chunks a runtime cuts from a raw (N, D) episode: from step 0, each the "
          "chunker's decision for the step where the previous one ended (what acttok compare measures).")
      .def(
          "chunk",
          [](const any_tokenizer& tok, nb::handle episode) {
            const matrix_d e = matrix_of(episode, "Tokenizer.chunk");
            nb::list out;
            for (auto& c : tok.chunk(e)) out.append(to_numpy(std::move(c)));
            return out;
          },
          arg("episode"), "The training chunks of an (N, D) episode (variable lengths for Stable-FAST).")
      .def(
          "normalize",
          [](const any_tokenizer& tok, nb::handle x) {
            return to_numpy(tok.normalize(matrix_of(x, "Tokenizer.normalize")));
          },
          arg("actions"), "Raw (N, D) actions → the normalized space the tokenizer works in.")
      .def(
          "complexity",
          [](const any_tokenizer& tok, nb::handle chunk) {
            return tok.complexity(matrix_of(chunk, "Tokenizer.complexity"));
          },
          arg("normalized_chunk"), "Non-zero quantized coefficients of a normalized chunk (Stable-FAST's measure).")
      .def("_to_json_text", [](const any_tokenizer& tok) { return tok.to_json().dump(); })
      .def("save", &any_tokenizer::save, arg("path"), "Writes the tokenizer as an acttok JSON file.")
      .def_static("load", &any_tokenizer::load, arg("path"),
                  "Reads an acttok tokenizer file, or a Hugging Face FAST directory as fast-hf.")
      .def(
          "export_hf",
          [](const any_tokenizer& tok, const std::filesystem::path& dir) {
            const auto* hf = tok.get<fast_hf>();
            if (hf == nullptr)
              detail::raise<invalid_input>("Tokenizer.export_hf: the ", tok.name(),
                                           " tokenizer is not a Hugging Face compatible FAST (fast-hf)");
            export_hf(*hf, dir);
          },
          arg("directory"), "Writes a fast-hf tokenizer as a Hugging Face directory.")
      .def("_hf_config",
           [](const any_tokenizer& tok) {
             const auto* hf = tok.get<fast_hf>();
             if (hf == nullptr) return nb::make_tuple(nb::none(), nb::none());
             return nb::make_tuple(hf->quantizer().scale(), hf->codec().min_token());
           })
      .def("__getstate__", [](const any_tokenizer& tok) { return tok.to_json().dump(); })
      .def("__setstate__",
           [](any_tokenizer& self, const std::string& state) { new (&self) any_tokenizer(from_json_text(state)); })
      .def("__copy__", [](const any_tokenizer& tok) { return any_tokenizer(tok); })
      .def("__deepcopy__", [](const any_tokenizer& tok, nb::handle) { return any_tokenizer(tok); }, arg("memo"))
      .def("__repr__", [](const any_tokenizer& tok) {
        std::ostringstream s;
        s << "acttok.Tokenizer(paradigm='" << tok.name() << "', fitted=" << (tok.fitted() ? "True" : "False");
        if (tok.fitted()) s << ", dims=" << tok.dims() << ", vocab_size=" << tok.vocab_size();
        s << ")";
        return s.str();
      });

  m.def("paradigms", [] { return any_tokenizer::names(); }, "The paradigm names acttok.fit and acttok.make accept.");
  m.def(
      "_options", [](const std::string& paradigm) { return any_tokenizer::paradigm(paradigm).defaults.dump(); },
      arg("paradigm"));
  m.def(
      "_make",
      [](const std::string& paradigm, const std::string& options_json) {
        nlohmann::json options;
        try {
          options = nlohmann::json::parse(options_json);
        } catch (const nlohmann::json::exception& e) {
          detail::raise<invalid_input>("acttok.make: the options are not JSON: ", e.what());
        }
        return any_tokenizer::make(paradigm, options);
      },
      arg("paradigm"), arg("options_json"));
  m.def(
      "_compare",
      [](nb::handle episodes, const std::string& settings_json, const std::string& name) {
        labeled_dataset data;
        data.name = name;
        data.episodes = matrices_of_list(episodes, "acttok.compare");
        if (data.episodes.empty()) detail::raise<invalid_input>("acttok.compare: no episodes");
        for (index d = 0; d < data.episodes.front().cols(); ++d) data.columns.push_back("a" + std::to_string(d));
        std::vector<sweep_axis> axes;
        const auto settings = comparison_settings_of(nlohmann::json::parse(settings_json), axes);
        nb::gil_scoped_release nogil;
        return to_json(axes.empty() ? compare(data, settings, name) : compare_sweep(data, settings, axes, name)).dump();
      },
      arg("episodes"), arg("settings_json"), arg("name"));
}

}  // namespace acttok::python
