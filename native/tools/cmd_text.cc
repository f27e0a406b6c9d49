// freetalker text --model M.ftm PROMPT... [--nearest K] [--captions DATASET] [--out emb.npy]
// How a model's text encoder reads prompts: tokens, unknown words, truncation, the nearest training
// captions (what the model will understand); optionally the embeddings.
#ifdef FT_HAVE_ENGINE

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/engine/caption_neighbours.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/io/npy.h"
#include "freetalker/train/caption_embeddings.h"
#include "output_set.h"

namespace ft::cli {
namespace {

std::string joined(const std::vector<std::string>& items) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : " ") + item;
  return text;
}

// The captions to compare with: a dataset's training split when named, else those the model lists.
std::vector<std::string> comparison_captions(const ModelBundle& model, const std::string& dataset) {
  if (dataset.empty()) return training_captions(model);
  return distinct_captions(TrainingDataset::load(dataset, "train"));  // the list the trainer stores
}

}  // namespace

void add_text_command(CLI::App& app) {
  struct Options {
    std::string model, output, captions;
    std::vector<std::string> prompts;
    int nearest = 5;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("text", "Show how a model's text encoder reads prompts (and write their embeddings)");
  sub->add_option("prompts", opt->prompts, "one or more prompts (\"\" = the null condition)")->required();
  sub->add_option("--model,-m", opt->model, "model file (.ftm)")->required()->check(CLI::ExistingFile);
  sub->add_option("--out,-o", opt->output, "write the embeddings as .npy, prompts × text_dim float32");
  sub->add_option("--nearest,-k", opt->nearest, "show this many nearest training captions (0 = none)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--captions", opt->captions,
                  "compare with this dataset's training captions (default: those the model file lists)")
      ->check(CLI::ExistingDirectory);
  sub->callback([opt] {
    OutputSet outputs({opt->model});
    if (!opt->output.empty()) outputs.add(opt->output, {".npy"}, "--out");
    const ModelBundle model = load_model(opt->model);
    TextEncoder text = TextEncoder::from_bundle(model, std::filesystem::path(opt->model).parent_path().string());
    std::printf("%s: text encoder %s → %d values\n", opt->model.c_str(), text.type().c_str(), text.output_dim());
    if (text.type() == "none")
      std::printf("  (this model was trained without a text encoder: only the empty prompt ∅ can be used)\n");
    const std::vector<std::string> captions =
        opt->nearest > 0 && text.type() != "none" ? comparison_captions(model, opt->captions) : std::vector<std::string>{};
    if (opt->nearest > 0 && captions.empty() && text.type() != "none")
      std::printf("  (the model file lists no training captions: give --captions DATASET to see the nearest ones)\n");
    const CaptionNeighbours neighbours = CaptionNeighbours::build(text, captions);
    for (const std::string& prompt : opt->prompts) {
      const TextPromptInfo info = text.inspect(prompt);
      std::printf("  \"%s\"\n    tokens: %s%s\n", prompt.c_str(), info.tokens.empty() ? "(none: ∅)" : joined(info.tokens).c_str(),
                  info.truncated ? "  (truncated: later words are ignored)" : "");
      if (!info.unknown_words.empty()) std::printf("    unknown words: %s\n", joined(info.unknown_words).c_str());
      const std::vector<CaptionMatch> near = neighbours.nearest(text, prompt, opt->nearest);
      if (!near.empty()) std::printf("    nearest training captions:\n");
      for (const CaptionMatch& m : near) std::printf("      %.3f  %s\n", m.cosine, m.caption.c_str());
    }
    if (!opt->output.empty()) {
      torch::NoGradGuard no_grad;
      const torch::Tensor e = text.encode(opt->prompts).contiguous().to(torch::kDouble);
      Matrix m = Eigen::Map<const Matrix>(e.data_ptr<double>(), e.size(0), e.size(1));
      outputs.write_all([&](const std::string&, const std::string& temporary) { write_npy(temporary, NpyArray::from_matrix(m, NpyDType::f32)); });
      std::printf("wrote %s: %ld × %ld\n", opt->output.c_str(), long(m.rows()), long(m.cols()));
    }
  });
}

}  // namespace ft::cli

#endif  // FT_HAVE_ENGINE
