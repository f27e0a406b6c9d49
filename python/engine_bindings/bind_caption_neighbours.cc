// ft.TextModel: a model's text encoder with its training captions, kept loaded (the add-on asks it for the
// nearest captions each time a prompt changes).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>

#include "freetalker/engine/caption_neighbours.h"
#include "path_convert.h"

namespace py = pybind11;

namespace {

struct TextModel {
  explicit TextModel(const std::string& model_path)
      : model(ft::load_model(model_path)),
        encoder(ft::TextEncoder::from_bundle(model, std::filesystem::path(model_path).parent_path().string())),
        neighbours(ft::CaptionNeighbours::build(encoder, ft::training_captions(model))) {}
  ft::ModelBundle model;
  ft::TextEncoder encoder;
  ft::CaptionNeighbours neighbours;
};

}  // namespace

void bind_caption_neighbours(py::module_& m) {
  py::class_<TextModel, std::shared_ptr<TextModel>>(m, "TextModel",
                                                    "A model's text encoder and its training captions, loaded once")
      .def(py::init([](const ft::py_convert::InputFile& file) { return std::make_shared<TextModel>(file.path); }),
           py::arg("model_path"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("encoder_type", [](const TextModel& t) { return t.encoder.type(); })
      .def_property_readonly("captions", [](const TextModel& t) { return t.neighbours.captions(); })
      .def(
          "nearest",
          [](TextModel& t, const std::string& prompt, int k) {
            std::vector<std::pair<std::string, double>> out;
            for (const ft::CaptionMatch& match : t.neighbours.nearest(t.encoder, prompt, k)) out.emplace_back(match.caption, match.cosine);
            return out;
          },
          py::arg("prompt"), py::arg("k") = 3, py::call_guard<py::gil_scoped_release>(),
          "[(caption, cosine)] of the k training captions nearest to the prompt, best first ([] for ∅)")
      .def(
          "unknown_words", [](const TextModel& t, const std::string& prompt) { return t.encoder.inspect(prompt).unknown_words; },
          py::arg("prompt"));
}
