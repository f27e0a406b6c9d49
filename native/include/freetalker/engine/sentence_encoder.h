// A pretrained sentence encoder (a BERT in the sentence-transformers layout, e.g. all-MiniLM-L6-v2), run
// on libtorch from the package's own files: no Python at run time.
//
//   ft::SentenceEncoder enc = ft::SentenceEncoder::load("assets/text_encoders/all-MiniLM-L6-v2");
//   torch::Tensor e = enc.encode({"takes a bow", "bows to the audience"});   // [2, 384], unit rows
//   float cosine = (e[0] * e[1]).sum().item<float>();                       // paraphrases score high
//
// The folder holds config.json (BERT shape), vocab.txt + tokenizer_config.json (uncased WordPiece,
// conditions/wordpiece_tokenizer.h), sentence_bert_config.json (max_seq_length), modules.json and
// 1_Pooling/config.json (mean pooling; a Normalize module → unit-length output) and model.safetensors.
// Forward as BERT: word + position + token-type-0 embeddings, LayerNorm, then per layer multi-head
// self-attention over the real tokens, residual + LayerNorm, GELU (erf) feed-forward, residual +
// LayerNorm; the output is the mean of the last layer over the real tokens. Frozen: no autograd.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "freetalker/conditions/wordpiece_tokenizer.h"

namespace ft {

struct SentenceEncoderShape {
  int hidden = 0, layers = 0, heads = 0, intermediate = 0, max_positions = 0;
  double layer_norm_eps = 1e-12;
};

class SentenceEncoder {
 public:
  // Throws ft::Error naming the folder and the missing or unsupported file/field.
  static SentenceEncoder load(const std::string& dir);

  // [N, dim] float32 on `device`; each text truncated to max_tokens() WordPiece tokens ([CLS], [SEP]
  // included). Texts are encoded in batches of similar length so padding costs little.
  torch::Tensor encode(const std::vector<std::string>& texts, const torch::Device& device = torch::kCPU) const;
  WordPieceEncoding tokenize(const std::string& text) const { return tokenizer_.encode(text, max_tokens_); }

  const WordPieceTokenizer& tokenizer() const { return tokenizer_; }
  int dim() const { return shape_.hidden; }
  int max_tokens() const { return max_tokens_; }
  bool normalized() const { return normalize_; }
  const std::string& dir() const { return dir_; }
  const SentenceEncoderShape& shape() const { return shape_; }
  void to(const torch::Device& device);

 private:
  torch::Tensor forward(const torch::Tensor& ids, const torch::Tensor& mask) const;  // [B, L] → [B, dim]
  const torch::Tensor& weight(const std::string& name) const;

  std::string dir_;
  SentenceEncoderShape shape_;
  WordPieceTokenizer tokenizer_;
  int max_tokens_ = 256;
  bool normalize_ = true;
  std::map<std::string, torch::Tensor> weights_;
  torch::Device device_ = torch::kCPU;
};

}  // namespace ft
