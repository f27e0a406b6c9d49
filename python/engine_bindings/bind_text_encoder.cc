// ft.text_embeddings / ft.pretrained_text_embeddings: any model's text encoder from Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>

#include "freetalker/engine/text_encoder.h"
#include "path_convert.h"

namespace py = pybind11;

namespace {

py::array_t<float> as_array(const torch::Tensor& e) {
  const torch::Tensor rows = e.to(torch::kCPU, torch::kFloat).contiguous();
  py::array_t<float> out({py::ssize_t(rows.size(0)), py::ssize_t(rows.size(1))});
  std::copy(rows.data_ptr<float>(), rows.data_ptr<float>() + rows.numel(), out.mutable_data());
  return out;
}

}  // namespace

void bind_text_encoder(py::module_& m) {
  m.def(
      "text_embeddings",
      [](const ft::py_convert::InputFile& model_file, const std::vector<std::string>& prompts) {
        const ft::ModelBundle model = ft::load_model(model_file.path);
        ft::TextEncoder text = ft::TextEncoder::from_bundle(model, std::filesystem::path(model_file.path).parent_path().string());
        torch::NoGradGuard no_grad;
        py::gil_scoped_release release;
        torch::Tensor e = text.encode(prompts);
        py::gil_scoped_acquire gil;
        return as_array(e);
      },
      py::arg("model_path"), py::arg("prompts"),
      "The model's text encoder applied to prompts: (N, text_dim) float32; \"\" (∅) gives a zero row.");
  m.def(
      "pretrained_text_embeddings",
      [](const std::vector<std::string>& prompts, const std::string& name) {
        ft::TextEncoder text = ft::TextEncoder::minilm(name);
        py::gil_scoped_release release;
        torch::Tensor e = text.encode(prompts);
        py::gil_scoped_acquire gil;
        return as_array(e);
      },
      py::arg("prompts"), py::arg("name") = ft::kMiniLmName,
      "The installed pretrained sentence encoder (./setup.sh) applied to prompts: (N, 384) float32, unit rows.");
}
