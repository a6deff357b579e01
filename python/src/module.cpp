// SPDX-License-Identifier: Apache-2.0
// acttok Python binding: the extension module acttok._acttok and its exception types, one per acttok error class.
#include "arrays.hpp"

#include <acttok/core/error.hpp>

namespace acttok::python {
void bind_tokenizer(nb::module_& m);
void bind_metrics(nb::module_& m);
void bind_split_fit(nb::module_& m);
}  // namespace acttok::python

namespace {

using namespace acttok::python;

/// A new exception type `acttok.<name>` deriving from `bases`, added to the module.
PyObject* add_exception(nb::module_& m, const char* name, nb::handle bases, const char* doc) {
  const std::string qualified = std::string("acttok.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw nb::python_error();
  m.attr(name) = nb::handle(type);
  return type;
}

}  // namespace

NB_MODULE(_acttok, m) {
  m.doc() = "acttok: robot action tokenizers (the C++ library's any_tokenizer and metrics)";
  auto& ex = exceptions();
  ex.error = add_exception(m, "Error", PyExc_RuntimeError, "Base of every error acttok raises (acttok::error).");
  ex.invalid_input = add_exception(m, "InvalidInput", nb::make_tuple(nb::handle(ex.error), nb::handle(PyExc_ValueError)),
                                   "The caller broke a precondition (acttok::invalid_input): wrong dtype, rank, "
                                   "shape, non-finite values, unknown options.");
  ex.decode_error = add_exception(m, "DecodeError", nb::make_tuple(nb::handle(ex.error), nb::handle(PyExc_ValueError)),
                                  "A code cannot become actions (acttok::decode_error).");
  ex.format_error = add_exception(m, "FormatError", ex.error,
                                  "A file or serialized tokenizer is malformed or missing (acttok::format_error).");
  // Most derived first: each C++ error becomes the Python type of its class, with the C++ message.
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    const auto& types = exceptions();
    try {
      std::rethrow_exception(p);
    } catch (const acttok::invalid_input& e) {
      PyErr_SetString(types.invalid_input, e.what());
    } catch (const acttok::decode_error& e) {
      PyErr_SetString(types.decode_error, e.what());
    } catch (const acttok::format_error& e) {
      PyErr_SetString(types.format_error, e.what());
    } catch (const acttok::error& e) {
      PyErr_SetString(types.error, e.what());
    }
  });
  bind_tokenizer(m);
  bind_metrics(m);
  bind_split_fit(m);
}
