// The action classifier and evaluate() on a real (small) choreographer corpus: the metrics tell a perfect
// subject from a frozen one, and the classifier recognises held-out clips.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include "freetalker/choreo/synthetic_dataset.h"
#include "freetalker/eval/action_classifier.h"
#include "freetalker/eval/evaluation.h"
#include "freetalker/eval/evaluation_baselines.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/motion/skeleton.h"
#include "test_support.h"

namespace {

// One corpus per test process: 360 clips, a quarter with espeak-ng speech. Its folder carries the process
// id (ctest runs these tests side by side, each in its own process) and goes when the process ends.
struct CorpusFolder {
  std::string path;
  ~CorpusFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

const std::string& corpus() {
  static const CorpusFolder folder = [] {
    const auto path = std::filesystem::temp_directory_path() / "freetalker-tests" /
                      ("evaluation-corpus-" + std::to_string(getpid()));
    std::filesystem::remove_all(path);
    ft::SynthConfig cfg;
    cfg.out = path.string();
    cfg.clips = 360;
    cfg.seed = 21;
    cfg.speech_fraction = 0.25;
    ft::synthesize_dataset(cfg);
    return CorpusFolder{path.string()};
  }();
  return folder.path;
}

ft::Matrix positions_of(const ft::DatasetClip& clip) {
  return ft::decode_features(ft::Skeleton::smplx_neutral(), clip.motion.cast<double>(), 20.0).positions;
}

std::string action_of(const std::string& id) {
  // ids name the action: synth_000017_bow, synth_000042_speech_walk_left
  const std::string rest = id.substr(std::string("synth_000000_").size());
  return rest.rfind("speech", 0) == 0 ? "speech" : rest;
}

}  // namespace

TEST(ActionClassifier, RecognisesHeldOutChoreographerClips) {
  const ft::TrainingDataset train = ft::TrainingDataset::load(corpus(), "train");
  const ft::TrainingDataset test = ft::TrainingDataset::load(corpus(), "test");
  std::vector<ft::Matrix> clips;
  std::vector<std::string> labels;
  for (const auto& c : train.clips)
    if (c.id.find("speech_") == std::string::npos) clips.push_back(positions_of(c)), labels.push_back(action_of(c.id));
  const ft::ActionClassifier classifier = ft::ActionClassifier::train(clips, labels, 20.0);
  EXPECT_EQ(classifier.classes().size(), 30u);   // 29 actions + speech
  int right = 0, total = 0;
  for (const auto& c : test.clips) {
    if (c.id.find("speech_") != std::string::npos) continue;
    ++total;
    right += classifier.predict(positions_of(c)) == action_of(c.id);
  }
  ASSERT_GT(total, 20);
  // 29 actions: chance is 3 %; the corpus has only ~8 training clips per action here.
  EXPECT_GT(double(right) / total, 0.6) << right << " of " << total;
  EXPECT_GT(classifier.training_accuracy(), 0.95);
}

TEST(ActionClassifier, DescriptorIgnoresWhereTheSpeakerStandsAndFaces) {
  const ft::TrainingDataset train = ft::TrainingDataset::load(corpus(), "train");
  const ft::Matrix p = positions_of(train.clips.front());
  const ft::Quat yaw(Eigen::AngleAxisd(1.1, ft::Vec3::UnitY()));
  ft::Matrix moved = p;
  for (int t = 0; t < p.rows(); ++t)
    for (int j = 0; j < 55; ++j)
      moved.row(t).segment<3>(3 * j) = (yaw * ft::Vec3(p.row(t).segment<3>(3 * j)) + ft::Vec3(2.0, 0.0, -3.0)).transpose();
  const Eigen::RowVectorXd a = ft::action_descriptor(p, 20.0), b = ft::action_descriptor(moved, 20.0);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9);
  ft_test::expect_error([&] { ft::action_descriptor(p.leftCols(66), 20.0); }, "165 columns");
}

TEST(Evaluate, MetricsSeparateAPerfectSubjectFromAFrozenOne) {
  const ft::TrainingDataset train = ft::TrainingDataset::load(corpus(), "train");
  const ft::TrainingDataset test = ft::TrainingDataset::load(corpus(), "test");
  // Perfect: the ground truth of a held-out clip when the request is one (its caption or audio), else a
  // still pose. Frozen: the still pose (the train mean row) always.
  std::map<std::string, ft::Matrix> by_caption;
  std::map<float, ft::Matrix> by_audio;
  for (const auto& c : test.clips) {
    if (!c.captions.empty() && c.audio.size() == 0) by_caption[c.captions.front()] = c.motion.cast<double>();
    if (c.audio.size() > 0) by_audio[c.audio.row(0).sum()] = c.motion.cast<double>();
  }
  Eigen::RowVectorXd still(659);
  for (int d = 0; d < 659; ++d) still(d) = train.mean[size_t(d)];
  const auto frozen_rows = [still](int frames) { return ft::Matrix(still.replicate(frames, 1)); };
  ft::EvalSubject perfect{"perfect", [&](const std::vector<ft::ClipRequest>& rs) {
                            std::vector<ft::Matrix> out;
                            for (const auto& r : rs) {
                              const ft::Matrix* gt = nullptr;
                              if (r.audio.size() > 0 && by_audio.count(r.audio.row(0).sum())) gt = &by_audio[r.audio.row(0).sum()];
                              else if (r.audio.size() == 0 && by_caption.count(r.text)) gt = &by_caption[r.text];
                              out.push_back(gt ? ft::Matrix(gt->topRows(r.frames)) : frozen_rows(r.frames));
                            }
                            return out;
                          }, {}};
  ft::EvalSubject frozen{"frozen", [&](const std::vector<ft::ClipRequest>& rs) {
                           std::vector<ft::Matrix> out;
                           for (const auto& r : rs) out.push_back(frozen_rows(r.frames));
                           return out;
                         }, {}};
  ft::EvalConfig config;
  config.data_dir = corpus();
  config.clips_per_source = 12;
  config.seam_segments = 4;
  config.sweep_clips = 1;
  int progress_calls = 0;
  const nlohmann::json report =
      ft::evaluate(config, {perfect, frozen, ft::nearest_neighbour_subject(train)}, [&](const ft::EvalProgress&) { ++progress_calls; });
  EXPECT_GT(progress_calls, 5);
  const auto& gt = report["ground_truth"];
  const auto& p = report["subjects"]["perfect"]["held_out"];
  const auto& f = report["subjects"]["frozen"]["held_out"];
  std::map<std::string, int> per_source;
  for (const auto& c : test.clips) ++per_source[c.source];
  int expected = 0;
  for (const auto& [source, n] : per_source) expected += std::min(n, 12);
  EXPECT_EQ(report["held_out_clips"].get<int>(), expected);
  EXPECT_NEAR(p["acceleration"]["ratio"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(p["frechet_kinetic"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR(p["ssim"]["mean"].get<double>(), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(p["action_accuracy"]["accuracy"].get<double>(), gt["action_accuracy"]["accuracy"].get<double>());
  EXPECT_GT(gt["action_accuracy"]["accuracy"].get<double>(), 0.5);
  // A still speaker: no motion, no diversity, far from the data, not the prompted action.
  EXPECT_LT(f["acceleration"]["ratio"].get<double>(), 0.01);
  EXPECT_GT(f["frechet_kinetic"].get<double>(), 10.0);
  EXPECT_LT(f["diversity"].get<double>(), 1e-6);
  EXPECT_LT(f["action_accuracy"]["accuracy"].get<double>(), p["action_accuracy"]["accuracy"].get<double>() - 0.2);
  EXPECT_LT(f["ssim"]["mean"].get<double>(), p["ssim"]["mean"].get<double>() - 0.2);
  // Retrieval by caption words finds the action for most held-out phrasings.
  const auto& nn = report["subjects"]["nearest"];
  EXPECT_GT(nn["phrasings"]["accuracy"].get<double>(), 0.5);
  EXPECT_TRUE(nn.contains("seams"));
  EXPECT_EQ(nn["seams"]["transitions"].get<int>(), 3);
  EXPECT_EQ(report["phrasings"]["seen_in_training_captions"].size(), 0u);
  // The γ sweep ran at every γ for the retrieval baseline, which switches from audio to text at ½.
  const auto& curve = nn["gamma_sweep"]["curve"];
  ASSERT_EQ(curve.size(), 7u);
  EXPECT_GT(curve[0]["p_speech"].get<double>(), curve[4]["p_speech"].get<double>());
}

TEST(Evaluate, BadConfigAndDatasetsAreNamed) {
  ft::EvalConfig config;
  ft_test::expect_error([&] { ft::evaluate(config, {}); }, "data_dir");
  config.data_dir = corpus();
  config.split = "holdout";
  ft_test::expect_error([&] { config.validate(); }, "split");
  config.split = "test";
  config.prompts_file = (ft_test::scratch_dir() / "missing.json").string();
  const ft::TrainingDataset train = ft::TrainingDataset::load(corpus(), "train");
  ft_test::expect_error([&] { ft::evaluate(config, {ft::nearest_neighbour_subject(train)}); }, "missing.json");
}
