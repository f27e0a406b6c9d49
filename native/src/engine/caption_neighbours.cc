#include "freetalker/engine/caption_neighbours.h"

#include <algorithm>

namespace ft {
namespace {

torch::Tensor unit_rows(const torch::Tensor& e) { return e / e.norm(2, 1, true).clamp_min(1e-12); }

}  // namespace

CaptionNeighbours CaptionNeighbours::build(TextEncoder& encoder, std::vector<std::string> captions) {
  torch::NoGradGuard no_grad;
  CaptionNeighbours n;
  n.captions_ = std::move(captions);
  n.unit_rows_ = n.captions_.empty() ? torch::zeros({0, encoder.output_dim()}) : unit_rows(encoder.encode(n.captions_));
  return n;
}

std::vector<CaptionMatch> CaptionNeighbours::nearest(TextEncoder& encoder, const std::string& prompt, int k) const {
  torch::NoGradGuard no_grad;
  std::vector<CaptionMatch> out;
  if (captions_.empty() || k < 1) return out;
  const torch::Tensor query = encoder.encode({prompt});
  if (query.abs().sum().item<float>() == 0.0f) return out;  // ∅
  const torch::Tensor cosine = torch::mv(unit_rows_, unit_rows(query)[0]);
  const int64_t count = std::min<int64_t>(k, cosine.size(0));
  const auto top = cosine.topk(count);
  const torch::Tensor values = std::get<0>(top), indices = std::get<1>(top);
  for (int64_t i = 0; i < count; ++i)
    out.push_back({captions_[std::size_t(indices[i].item<int64_t>())], values[i].item<double>()});
  return out;
}

std::vector<std::string> training_captions(const ModelBundle& model) {
  const auto found = model.training.find("captions");
  if (found == model.training.end() || !found->is_array()) return {};
  std::vector<std::string> out;
  for (const auto& c : *found)
    if (c.is_string() && !c.get<std::string>().empty()) out.push_back(c.get<std::string>());
  return out;
}

}  // namespace ft
