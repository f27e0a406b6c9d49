// Few-step distillation (TrainerConfig::distill_from, issue 20): a student made for 3 DDIM steps lands
// where its teacher's long chain does, where the teacher itself at 3 steps does not.
#include <gtest/gtest.h>

#include <filesystem>

#include "freetalker/base/error.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/train/trainer.h"
#include "test_support.h"
#include "train/sine_dataset.h"

namespace {

namespace fs = std::filesystem;
using namespace ft_test::sine;

// Each clip's audio, ∅ text, DDIM over `steps`, the same starting noise for every call.
torch::Tensor ddim_samples(const std::string& model_path, int steps) {
  const ft::ModelBundle model = ft::load_model(model_path);
  const ft::DenoiserConfig& config = model.config;
  const torch::Tensor audio = torch::stack({clip_audio(0), clip_audio(1), clip_audio(2)});
  ft::GuidedConditions conditions{torch::zeros({3, config.text_dim}), std::vector<bool>(3, false), audio,
                                  std::vector<double>(3, 0.0)};
  ft::SamplerConfig sampler;
  sampler.steps = steps;
  sampler.method = ft::SamplerMethod::ddim;
  sampler.seed = 5;
  return ft::sample(ft::guided_predictor(model.denoiser, conditions), {3, kRows, config.motion_dim},
                    ft::NoiseSchedule::cosine(config.diffusion_steps), sampler);
}

ft::TrainerConfig teacher_config(const fs::path& dir) {
  ft::TrainerConfig config = tiny_config(dir);
  config.model = (dir / "teacher.ftm").string();
  config.steps = 600;
  config.learning_rate = 1e-3;
  config.denoiser.dropout = 0.0;
  config.text_drop = 0.0;
  return config;
}

ft::TrainerConfig student_config(const fs::path& dir) {
  ft::TrainerConfig config = tiny_config(dir);
  config.model = (dir / "student.ftm").string();
  config.distill_from = (dir / "teacher.ftm").string();
  config.distill_steps = 3;
  config.distill_substeps = 8;
  config.steps = 300;
  config.learning_rate = 5e-4;
  config.text_drop = 0.0;
  return config;
}

TEST(Distillation, ThreeStepStudentLandsWhereTheTeachersLongChainDoes) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::train(teacher_config(dir));
  const ft::TrainingReport report = ft::train(student_config(dir));
  EXPECT_EQ(report.steps_done, 300);
  EXPECT_EQ(report.start_step, 0);  // a new student starts its own count, not the teacher's 600

  const std::string teacher = (dir / "teacher.ftm").string(), student = (dir / "student.ftm").string();
  const torch::Tensor reference = ddim_samples(teacher, 50);
  const double teacher_error = (ddim_samples(teacher, 3) - reference).abs().mean().item<double>();
  const double student_error = (ddim_samples(student, 3) - reference).abs().mean().item<double>();
  std::printf("[ distill ] mean abs distance to the teacher's 50-step samples: teacher at 3 steps %.4f, "
              "student at 3 steps %.4f\n", teacher_error, student_error);
  // Measured 0.041 against 0.073 (seeded). A student that learnt nothing useful stays at the teacher's
  // 3-step error or drifts above it (lr 1e-3: 0.127); one not trained on the last step, t = 0, where
  // the sampler returns x̂0 itself, reached only 0.052.
  EXPECT_LT(student_error, 0.75 * teacher_error);

  const ft::ModelBundle stored = ft::load_model(student);
  EXPECT_EQ(stored.card["distillation"]["teacher"], "teacher.ftm");
  EXPECT_EQ(stored.card["distillation"]["sampling"]["steps"], 3);
  EXPECT_EQ(stored.card["distillation"]["sampling"]["method"], "ddim");
  EXPECT_EQ(stored.training["config"]["distill"]["substeps"], 8);
  EXPECT_TRUE(torch::equal(stored.mean, ft::load_model(teacher).mean));  // the teacher's normalisation

  ft::TrainerConfig plain = student_config(dir);  // resumed without its teacher: refused, file kept
  plain.distill_from.clear();
  plain.steps = 310;
  ft_test::expect_error([&] { ft::train(plain); }, "is a distilled student");
  EXPECT_EQ(ft::load_model(student).training["step"], 300);
}

TEST(Distillation, BadTeachersAndStepCountsAreRefusedByName) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig teacher = teacher_config(dir);
  teacher.steps = 5;
  ft::train(teacher);

  using ft_test::expect_error;
  ft::TrainerConfig missing = student_config(dir);
  missing.distill_from = (dir / "nope.ftm").string();
  expect_error([&] { ft::train(missing); }, "'distill_from' names no file");

  ft::TrainerConfig one_step = student_config(dir);
  one_step.distill_steps = 1;
  expect_error([&] { ft::train(one_step); }, "'distill_steps' must be at least 2");

  ft::TrainerConfig too_fine = student_config(dir);  // 60 steps of 100 leave < 8 timesteps per step
  too_fine.distill_steps = 60;
  expect_error([&] { ft::train(too_fine); }, "leave fewer than 8 timesteps");

  // A student whose stats differ from the teacher's (an existing model resumed as the student).
  ft::ModelBundle other = ft::load_model(teacher.model);
  other.mean = other.mean + 1.0;
  ft::save_model((dir / "other.ftm").string(), other);
  ft::TrainerConfig mismatched = student_config(dir);
  mismatched.model = (dir / "other.ftm").string();
  mismatched.steps = 10;
  expect_error([&] { ft::train(mismatched); }, "teacher.ftm: cannot distil from this teacher: its motion statistics");
  EXPECT_FALSE(fs::exists(dir / "student.ftm"));  // nothing written by a refused run
}

}  // namespace
