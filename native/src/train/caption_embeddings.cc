#include "freetalker/train/caption_embeddings.h"

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unordered_map>
#include <unordered_set>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/io/npy.h"

namespace ft {
namespace {

namespace fs = std::filesystem;

// A cached row may differ from a fresh one by float rounding across thread counts, not by more.
constexpr float kSameEncoderTolerance = 1e-4f;

struct CaptionTable {
  std::vector<std::string> captions;
  MatrixF rows;  // captions × dim
};

std::string cache_stem(const TextEncoder& encoder) {
  std::string name = encoder.type() + "-" + encoder.name();
  for (char& c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_')) c = '_';
  return name;
}

MatrixF encode_rows(TextEncoder& encoder, const std::vector<std::string>& captions) {
  torch::NoGradGuard no_grad;
  MatrixF rows(static_cast<Eigen::Index>(captions.size()), encoder.output_dim());
  if (captions.empty()) return rows;
  const torch::Tensor e = encoder.encode(captions).to(torch::kCPU, torch::kFloat).contiguous();
  std::memcpy(rows.data(), e.data_ptr<float>(), sizeof(float) * static_cast<std::size_t>(e.numel()));
  return rows;
}

// The cached table, or empty when absent, unreadable or made by another encoder.
CaptionTable read_cache(const fs::path& npy, const fs::path& json, TextEncoder& encoder, std::string& note) {
  if (!fs::exists(npy) || !fs::exists(json)) return {};
  try {
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    CaptionTable table{j.at("captions").get<std::vector<std::string>>(), read_npy(npy.string()).matrix().cast<float>()};
    if (table.rows.rows() != Eigen::Index(table.captions.size()) || table.rows.cols() != encoder.output_dim()) {
      note = npy.string() + " does not match its caption list: rebuilt";
      return {};
    }
    if (!table.captions.empty()) {
      const MatrixF fresh = encode_rows(encoder, {table.captions.front()});
      if ((fresh.row(0) - table.rows.row(0)).cwiseAbs().maxCoeff() > kSameEncoderTolerance) {
        note = npy.string() + " was made by another encoder: rebuilt";
        return {};
      }
    }
    return table;
  } catch (const std::exception& e) {
    note = npy.string() + " unreadable (" + e.what() + "): rebuilt";
    return {};
  }
}

bool write_cache(const fs::path& npy, const fs::path& json, const TextEncoder& encoder, const CaptionTable& table,
                 std::string& note) {
  try {
    fs::create_directories(npy.parent_path());
    const fs::path npy_tmp = npy.string() + ".tmp", json_tmp = json.string() + ".tmp";
    write_npy(npy_tmp.string(), NpyArray::from_matrix(table.rows.cast<double>(), NpyDType::f32));
    {
      std::ofstream out(json_tmp);
      out << nlohmann::json{{"encoder", encoder.type()}, {"name", encoder.name()}, {"captions", table.captions}}.dump(1);
      if (!out) throw Error(json_tmp.string() + ": cannot write (" + os_error_text(errno) + ")");
    }
    fs::rename(npy_tmp, npy);
    fs::rename(json_tmp, json);
    return true;
  } catch (const std::exception& e) {
    note = std::string("caption embeddings not cached: ") + e.what();
    return false;
  }
}

}  // namespace

std::vector<std::string> distinct_captions(const TrainingDataset& data) {
  std::vector<std::string> out;
  std::unordered_set<std::string> seen;
  for (const auto& clip : data.clips)
    for (const std::string& caption : clip.captions)
      if (seen.insert(caption).second) out.push_back(caption);
  return out;
}

CaptionEmbeddingReport attach_caption_embeddings(TrainingDataset& data, TextEncoder& encoder, const std::string& dataset_dir) {
  CaptionEmbeddingReport report;
  const fs::path dir = fs::path(dataset_dir) / "caption_embeddings";
  const fs::path npy = dir / (cache_stem(encoder) + ".npy"), json = dir / (cache_stem(encoder) + ".json");
  CaptionTable table = read_cache(npy, json, encoder, report.note);
  std::unordered_map<std::string, Eigen::Index> row_of;
  for (std::size_t i = 0; i < table.captions.size(); ++i) row_of.emplace(table.captions[i], Eigen::Index(i));
  const std::vector<std::string> captions = distinct_captions(data);
  std::vector<std::string> missing;
  for (const std::string& caption : captions)
    if (!row_of.count(caption)) missing.push_back(caption);
  report.cached = static_cast<int>(captions.size() - missing.size());
  report.computed = static_cast<int>(missing.size());
  if (!missing.empty()) {
    const MatrixF fresh = encode_rows(encoder, missing);
    MatrixF grown(table.rows.rows() + fresh.rows(), encoder.output_dim());
    if (table.rows.rows() > 0) grown.topRows(table.rows.rows()) = table.rows;
    grown.bottomRows(fresh.rows()) = fresh;
    for (const std::string& caption : missing) {
      row_of.emplace(caption, Eigen::Index(table.captions.size()));
      table.captions.push_back(caption);
    }
    table.rows = std::move(grown);
    if (write_cache(npy, json, encoder, table, report.note)) report.file = npy.string();
  } else {
    report.file = npy.string();
  }
  for (auto& clip : data.clips) {
    clip.text = MatrixF(static_cast<Eigen::Index>(clip.captions.size()), encoder.output_dim());
    for (std::size_t k = 0; k < clip.captions.size(); ++k) clip.text.row(Eigen::Index(k)) = table.rows.row(row_of.at(clip.captions[k]));
  }
  data.text_dim = encoder.output_dim();
  return report;
}

}  // namespace ft
