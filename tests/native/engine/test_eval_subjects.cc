// The evaluation's model subjects: a request's motion does not depend on its batch, and the untrained
// baseline is the same network with other weights, cleaned up with the subject.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "freetalker/engine/eval_subjects.h"
#include "test_support.h"

namespace {

const std::string kModel = ft_test::test_data_path("models/synth-small.ftm");

std::vector<ft::ClipRequest> requests() {
  const char* prompts[] = {"a person waves with the left hand", "someone bows", "", "a man walks forward"};
  std::vector<ft::ClipRequest> out;
  for (int i = 0; i < 4; ++i) {
    ft::ClipRequest r;
    r.text = prompts[i];
    r.frames = 40 + 20 * i;
    r.seed = 77 + std::uint64_t(i);
    out.push_back(r);
  }
  out[2].audio = ft::MatrixF::Zero(out[2].frames, 1133);   // a silent speech request
  out[2].gamma = 0.5;
  return out;
}

}  // namespace

TEST(EvalSubjects, MotionDoesNotDependOnTheBatch) {
  ft::EvalSamplingConfig one, four;
  one.steps = four.steps = 5;
  one.max_batch = 1;
  four.max_batch = 4;
  const auto a = ft::model_subject("a", kModel, one).sample(requests());
  const auto b = ft::model_subject("b", kModel, four).sample(requests());
  ASSERT_EQ(a.size(), 4u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].rows(), requests()[i].frames);
    EXPECT_EQ(a[i].cols(), 659);
    EXPECT_LT((a[i] - b[i]).cwiseAbs().maxCoeff(), 1e-4) << "request " << i;
  }
  EXPECT_GT((a[0] - a[1].topRows(40)).cwiseAbs().maxCoeff(), 1e-3);   // different prompts, different motion
}

TEST(EvalSubjects, UntrainedBaselineHasOtherWeightsAndRemovesItsFile) {
  ft::EvalSamplingConfig config;
  config.steps = 5;
  std::vector<ft::Matrix> trained, untrained;
  {
    auto subject = ft::untrained_subject("untrained", kModel, config);
    untrained = subject.sample(requests());
    trained = ft::model_subject("model", kModel, config).sample(requests());
    int files = 0;
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
      files += e.path().filename().string().rfind("freetalker-untrained-", 0) == 0;
    EXPECT_GE(files, 1);
  }
  EXPECT_GT((trained[0] - untrained[0]).cwiseAbs().maxCoeff(), 0.1);
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
    EXPECT_NE(e.path().filename().string().rfind("freetalker-untrained-" + std::to_string(getpid()), 0), 0u) << e.path();
  ft::EvalSamplingConfig bad;
  bad.method = "euler";
  ft_test::expect_error([&] { ft::model_subject("m", kModel, bad); }, "method");
}
