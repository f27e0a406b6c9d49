#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/conditions/clip_tokenizer.h"
#include "path_convert.h"

namespace py = pybind11;

void bind_clip_tokenizer(py::module_& m) {
  m.def("clip_clean_text", &ft::clip_clean_text, py::arg("text"), "CLIP's text cleaning (ftfy subset, html, lower)");
  py::class_<ft::ClipTokenizer>(m, "ClipTokenizer", "CLIP's byte-level BPE tokenizer (for the clip text encoder)")
      .def_static(
          "load", [](const ft::py_convert::InputFile& file) { return ft::ClipTokenizer::load(file.path); }, py::arg("path"),
          "From bpe_simple_vocab_16e6.txt(.gz)")
      .def_property_readonly("vocab_size", &ft::ClipTokenizer::vocab_size)
      .def_property_readonly("sot", &ft::ClipTokenizer::sot)
      .def_property_readonly("eot", &ft::ClipTokenizer::eot)
      .def("encode", &ft::ClipTokenizer::encode, py::arg("text"))
      .def("decode", &ft::ClipTokenizer::decode, py::arg("ids"))
      .def(
          "tokenize",
          [](const ft::ClipTokenizer& t, const std::string& text, int max_tokens, int context_length) {
            const ft::ClipTokens r = t.tokenize_report(text, max_tokens, context_length);
            return py::make_tuple(r.ids, r.truncated);
          },
          py::arg("text"), py::arg("max_tokens") = ft::kClipMaxTokens, py::arg("context_length") = ft::kClipContextLength,
          "(ids, truncated): [sot] + at most max_tokens BPE ids + [eot], zero-padded");
}
