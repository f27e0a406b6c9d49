#include "freetalker/engine/sentence_encoder.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "freetalker/base/error.h"
#include "freetalker/io/safetensors.h"

namespace ft {
namespace {

namespace fs = std::filesystem;

// Texts per forward pass: enough to keep the GEMMs efficient, few enough that a 256-token batch stays
// small (64 × 256 × 384 floats per activation).
constexpr std::size_t kEncodeBatch = 64;

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": missing (not a sentence-transformers model folder?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": not valid JSON: " + e.what());
  }
}

int positive_int(const nlohmann::json& j, const char* key, const fs::path& file) {
  if (!j.contains(key) || !j.at(key).is_number_integer() || j.at(key).get<int>() < 1)
    throw Error(file.string() + ": '" + key + "' must be a positive integer");
  return j.at(key).get<int>();
}

SentenceEncoderShape read_shape(const fs::path& dir) {
  const fs::path file = dir / "config.json";
  const nlohmann::json c = read_json(file);
  if (c.value("model_type", std::string()) != "bert")
    throw Error(file.string() + ": model_type '" + c.value("model_type", std::string()) + "' is not supported (only bert)");
  if (c.value("hidden_act", std::string("gelu")) != "gelu")
    throw Error(file.string() + ": hidden_act '" + c.value("hidden_act", std::string()) + "' is not supported (only gelu)");
  if (c.value("position_embedding_type", std::string("absolute")) != "absolute")
    throw Error(file.string() + ": only absolute position embeddings are supported");
  SentenceEncoderShape s;
  s.hidden = positive_int(c, "hidden_size", file);
  s.layers = positive_int(c, "num_hidden_layers", file);
  s.heads = positive_int(c, "num_attention_heads", file);
  s.intermediate = positive_int(c, "intermediate_size", file);
  s.max_positions = positive_int(c, "max_position_embeddings", file);
  if (c.contains("layer_norm_eps") && c.at("layer_norm_eps").is_number()) s.layer_norm_eps = c.at("layer_norm_eps").get<double>();
  if (s.hidden % s.heads != 0) throw Error(file.string() + ": hidden_size is not a multiple of num_attention_heads");
  return s;
}

// Mean pooling must be what the model was trained with; a Normalize module makes the output unit length.
bool read_pooling(const fs::path& dir) {
  const nlohmann::json modules = read_json(dir / "modules.json");
  bool normalize = false;
  fs::path pooling_dir;
  for (const auto& m : modules) {
    const std::string type = m.value("type", std::string());
    if (type.find("Pooling") != std::string::npos) pooling_dir = dir / m.value("path", std::string());
    if (type.find("Normalize") != std::string::npos) normalize = true;
  }
  if (pooling_dir.empty()) throw Error((dir / "modules.json").string() + ": no Pooling module");
  const fs::path file = pooling_dir / "config.json";
  const nlohmann::json p = read_json(file);
  if (!p.value("pooling_mode_mean_tokens", false) || p.value("pooling_mode_cls_token", false) ||
      p.value("pooling_mode_max_tokens", false) || p.value("pooling_mode_mean_sqrt_len_tokens", false))
    throw Error(file.string() + ": only mean-token pooling is supported");
  return normalize;
}

WordPieceTokenizer read_tokenizer(const fs::path& dir) {
  const fs::path config = dir / "tokenizer_config.json";
  if (fs::exists(config)) {
    const nlohmann::json t = read_json(config);
    if (!t.value("do_lower_case", true))
      throw Error(config.string() + ": cased tokenizers are not supported (do_lower_case is false)");
  }
  return WordPieceTokenizer::load((dir / "vocab.txt").string());
}

std::vector<std::string> expected_tensors(const SentenceEncoderShape& s) {
  std::vector<std::string> names = {"embeddings.word_embeddings.weight", "embeddings.position_embeddings.weight",
                                    "embeddings.token_type_embeddings.weight", "embeddings.LayerNorm.weight",
                                    "embeddings.LayerNorm.bias"};
  const char* per_layer[] = {"attention.self.query", "attention.self.key", "attention.self.value", "attention.output.dense",
                             "intermediate.dense", "output.dense"};
  for (int i = 0; i < s.layers; ++i) {
    const std::string p = "encoder.layer." + std::to_string(i) + ".";
    for (const char* dense : per_layer) {
      names.push_back(p + dense + ".weight");
      names.push_back(p + dense + ".bias");
    }
    for (const char* norm : {"attention.output.LayerNorm", "output.LayerNorm"}) {
      names.push_back(p + norm + ".weight");
      names.push_back(p + norm + ".bias");
    }
  }
  return names;
}

std::map<std::string, torch::Tensor> read_weights(const fs::path& dir, const SentenceEncoderShape& shape) {
  const fs::path file = dir / "model.safetensors";
  if (!fs::exists(file)) throw Error(file.string() + ": missing (only safetensors weights are read)");
  const SafetensorsFile st = SafetensorsFile::read(file.string());
  std::map<std::string, torch::Tensor> weights;
  for (const std::string& name : expected_tensors(shape)) {
    // Checkpoints saved from BertModel name tensors without a prefix; from BertFor* with "bert.".
    const std::string stored = st.contains(name) ? name : "bert." + name;
    if (!st.contains(stored)) throw Error(file.string() + ": tensor '" + name + "' missing");
    std::vector<float> values = st.floats(stored);
    weights[name] = torch::from_blob(values.data(), st.at(stored).shape, torch::kFloat).clone();
  }
  return weights;
}

torch::Tensor layer_norm(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b, double eps) {
  return torch::layer_norm(x, {x.size(-1)}, w, b, eps);
}

}  // namespace

SentenceEncoder SentenceEncoder::load(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error(dir + ": sentence encoder folder not found");
  SentenceEncoder e;
  e.dir_ = dir;
  e.shape_ = read_shape(dir);
  e.normalize_ = read_pooling(dir);
  e.tokenizer_ = read_tokenizer(dir);
  const fs::path st_config = fs::path(dir) / "sentence_bert_config.json";
  if (fs::exists(st_config)) e.max_tokens_ = positive_int(read_json(st_config), "max_seq_length", st_config);
  e.max_tokens_ = std::min(e.max_tokens_, e.shape_.max_positions);
  if (e.max_tokens_ < 2) throw Error(st_config.string() + ": max_seq_length must be at least 2");
  e.weights_ = read_weights(dir, e.shape_);
  const torch::Tensor& words = e.weight("embeddings.word_embeddings.weight");
  if (words.dim() != 2 || words.size(0) != e.tokenizer_.size() || words.size(1) != e.shape_.hidden)
    throw Error(dir + ": word embeddings " + c10::str(words.sizes()) + " do not match vocab.txt (" +
                std::to_string(e.tokenizer_.size()) + " tokens) and hidden_size " + std::to_string(e.shape_.hidden));
  return e;
}

const torch::Tensor& SentenceEncoder::weight(const std::string& name) const { return weights_.at(name); }

void SentenceEncoder::to(const torch::Device& device) {
  device_ = device;
  for (auto& [name, w] : weights_) w = w.to(device);
}

torch::Tensor SentenceEncoder::forward(const torch::Tensor& ids, const torch::Tensor& mask) const {
  const int64_t b = ids.size(0), n = ids.size(1), h = shape_.hidden, heads = shape_.heads, d = h / heads;
  const double eps = shape_.layer_norm_eps;
  torch::Tensor x = weight("embeddings.word_embeddings.weight").index_select(0, ids.reshape(-1)).view({b, n, h}) +
                    weight("embeddings.position_embeddings.weight").slice(0, 0, n).unsqueeze(0) +
                    weight("embeddings.token_type_embeddings.weight")[0];
  x = layer_norm(x, weight("embeddings.LayerNorm.weight"), weight("embeddings.LayerNorm.bias"), eps);
  // Padded keys get a large negative score, so each real token attends only to real tokens.
  const torch::Tensor key_bias = ((1.0 - mask) * -1e9).view({b, 1, 1, n});
  for (int i = 0; i < shape_.layers; ++i) {
    const std::string p = "encoder.layer." + std::to_string(i) + ".";
    auto dense = [&](const std::string& name, const torch::Tensor& v) {
      return torch::linear(v, weight(p + name + ".weight"), weight(p + name + ".bias"));
    };
    auto split_heads = [&](const torch::Tensor& v) { return v.view({b, n, heads, d}).transpose(1, 2); };
    const torch::Tensor q = split_heads(dense("attention.self.query", x));
    const torch::Tensor k = split_heads(dense("attention.self.key", x));
    const torch::Tensor v = split_heads(dense("attention.self.value", x));
    const torch::Tensor attention = torch::softmax(torch::matmul(q, k.transpose(-1, -2)) / std::sqrt(double(d)) + key_bias, -1);
    const torch::Tensor context = torch::matmul(attention, v).transpose(1, 2).reshape({b, n, h});
    x = layer_norm(dense("attention.output.dense", context) + x, weight(p + "attention.output.LayerNorm.weight"),
                   weight(p + "attention.output.LayerNorm.bias"), eps);
    const torch::Tensor ff = dense("output.dense", torch::gelu(dense("intermediate.dense", x)));
    x = layer_norm(ff + x, weight(p + "output.LayerNorm.weight"), weight(p + "output.LayerNorm.bias"), eps);
  }
  const torch::Tensor m = mask.unsqueeze(-1);
  torch::Tensor pooled = (x * m).sum(1) / m.sum(1).clamp_min(1e-9);
  if (normalize_) pooled = pooled / pooled.norm(2, 1, true).clamp_min(1e-12);
  return pooled;
}

torch::Tensor SentenceEncoder::encode(const std::vector<std::string>& texts, const torch::Device& device) const {
  torch::NoGradGuard no_grad;
  std::vector<WordPieceEncoding> tokens;
  tokens.reserve(texts.size());
  for (const std::string& text : texts) tokens.push_back(tokenize(text));
  // Sorted by length, so each batch pads little; the rows go back to the caller's order at the end.
  std::vector<std::size_t> order(texts.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) { return tokens[a].ids.size() < tokens[c].ids.size(); });
  torch::Tensor out = torch::zeros({int64_t(texts.size()), shape_.hidden}, torch::kFloat);
  for (std::size_t start = 0; start < order.size(); start += kEncodeBatch) {
    const std::size_t end = std::min(order.size(), start + kEncodeBatch);
    const int64_t longest = int64_t(tokens[order[end - 1]].ids.size());
    torch::Tensor ids = torch::full({int64_t(end - start), longest}, int64_t(tokenizer_.pad_id()), torch::kLong);
    torch::Tensor mask = torch::zeros({int64_t(end - start), longest}, torch::kFloat);
    auto id_acc = ids.accessor<int64_t, 2>();
    auto mask_acc = mask.accessor<float, 2>();
    for (std::size_t r = start; r < end; ++r)
      for (std::size_t k = 0; k < tokens[order[r]].ids.size(); ++k) {
        id_acc[int64_t(r - start)][int64_t(k)] = tokens[order[r]].ids[k];
        mask_acc[int64_t(r - start)][int64_t(k)] = 1.0f;
      }
    const torch::Tensor rows = forward(ids.to(device_), mask.to(device_)).to(torch::kCPU);
    for (std::size_t r = start; r < end; ++r) out[int64_t(order[r])] = rows[int64_t(r - start)];
  }
  return out.to(device);
}

}  // namespace ft
