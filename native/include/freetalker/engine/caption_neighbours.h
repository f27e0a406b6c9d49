// The training captions nearest to a prompt in a model's text-embedding space: what the model will make
// of the prompt, shown by `freetalker text` and under the add-on's prompt field.
//
//   ft::ModelBundle model = ft::load_model("assets/models/default.ftm");
//   ft::TextEncoder text = ft::TextEncoder::from_bundle(model, "assets/models");
//   ft::CaptionNeighbours near = ft::CaptionNeighbours::build(text, ft::training_captions(model));
//   for (const ft::CaptionMatch& m : near.nearest(text, "greets the audience with a raised hand", 3))
//     std::printf("%.2f  %s\n", m.cosine, m.caption.c_str());     // 0.71  a man waves with his right hand …
//
// Cosine similarity of the encoder's embeddings (unit length for minilm; the builtin encoder's are
// normalised here). The empty prompt ∅ has no neighbours.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "freetalker/engine/model_file.h"
#include "freetalker/engine/text_encoder.h"

namespace ft {

struct CaptionMatch {
  std::string caption;
  double cosine = 0;
};

class CaptionNeighbours {
 public:
  static CaptionNeighbours build(TextEncoder& encoder, std::vector<std::string> captions);
  // The k most similar captions, best first (fewer when there are fewer captions).
  std::vector<CaptionMatch> nearest(TextEncoder& encoder, const std::string& prompt, int k) const;
  const std::vector<std::string>& captions() const { return captions_; }

 private:
  std::vector<std::string> captions_;
  torch::Tensor unit_rows_;  // [captions, D], each row of length 1 (or 0 for an empty caption)
};

// The distinct training captions a model file lists (training.captions, written by `freetalker train`);
// empty for models trained before it did.
std::vector<std::string> training_captions(const ModelBundle& model);

}  // namespace ft
