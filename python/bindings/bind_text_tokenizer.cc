#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "freetalker/conditions/text_tokenizer.h"

namespace py = pybind11;

void bind_text_tokenizer(py::module_& m) {
  m.attr("MAX_TEXT_TOKENS") = ft::kMaxTextTokens;
  m.def("normalize_text", &ft::normalize_text, py::arg("text"), "The builtin encoder's text normaliser");
  m.def("stem_word", &ft::stem_word, py::arg("word"), "The builtin encoder's light English stemmer");
  m.def("tokenize", &ft::tokenize, py::arg("text"), "normalize + split + stem (at most MAX_TEXT_TOKENS)");
  py::class_<ft::TextVocabulary>(m, "TextVocabulary",
                                 "The builtin text encoder's vocabulary (stored in a model file's manifest)")
      .def(py::init<>())
      .def_static("build", &ft::TextVocabulary::build, py::arg("captions"), py::arg("min_count") = 1,
                  py::arg("hash_buckets") = 1024)
      .def_static(
          "from_json", [](const std::string& text) { return ft::TextVocabulary::from_json(nlohmann::json::parse(text)); },
          py::arg("json_text"), "From the JSON text of a model manifest's text_encoder.vocabulary")
      .def("to_json", [](const ft::TextVocabulary& v) { return v.to_json().dump(); })
      .def_property_readonly("words", &ft::TextVocabulary::words)
      .def_property_readonly("hash_buckets", &ft::TextVocabulary::hash_buckets)
      .def("__len__", &ft::TextVocabulary::size)
      .def("__contains__", &ft::TextVocabulary::contains)
      .def("encode", &ft::TextVocabulary::encode, py::arg("prompt"))
      .def("unknown_words", &ft::TextVocabulary::unknown_words, py::arg("prompt"),
           "The prompt's words whose stem was never seen in training (the add-on shows them)");
}
