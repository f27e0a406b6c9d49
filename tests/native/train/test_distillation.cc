// Few-step distillation (TrainerConfig::distill_from, issue 20): a student made for 3 DDIM steps lands
// where its teacher's long chain does, where the teacher itself at 3 steps does not.
// Guided (distill_guidance): a student with γ as its input lands nearer the teacher's guided chain at
// γ 2.5 than the per-branch student's mixed branches do.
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

// Clips 1 and 2 by their text alone (no speech), guided at γ, DDIM over `steps`, fixed noise.
torch::Tensor guided_samples(const std::string& model_path, int steps, double gamma) {
  const ft::ModelBundle model = ft::load_model(model_path);
  const ft::DenoiserConfig& config = model.config;
  constexpr int kItems = 6;  // each clip's text three times, each from its own noise
  std::vector<torch::Tensor> rows;
  for (int i = 0; i < kItems; ++i) rows.push_back(torch::full({config.text_dim}, i % 2 ? 1.0f : 0.5f));
  ft::GuidedConditions conditions{torch::stack(rows), std::vector<bool>(kItems, true),
                                  torch::zeros({kItems, kRows, config.audio_dim}), std::vector<double>(kItems, gamma)};
  ft::SamplerConfig sampler;
  sampler.steps = steps;
  sampler.method = ft::SamplerMethod::ddim;
  sampler.seed = 5;
  return ft::sample(ft::guided_predictor(model.denoiser, conditions), {kItems, kRows, config.motion_dim},
                    ft::NoiseSchedule::cosine(config.diffusion_steps), sampler);
}

// Guidance-aware distillation (distill_guidance): at γ 2.5 the per-branch student's two branches,
// mixed by eq. 2, drift from the teacher's guided chain; the guided student, which learnt that chain
// with γ as its input, lands nearer it — in one forward per step instead of two.
TEST(Distillation, AGuidedStudentFollowsTheTeachersGuidedChain) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data", /*captions=*/true, kTextDim, /*silent_text_clips=*/true);
  ft::TrainerConfig teacher = teacher_config(dir);
  teacher.text_drop = 0.3;          // the ∅ branch must be learnt for guidance to mean anything
  teacher.denoiser.text_frames = 1; // through token 0 alone this tiny teacher ignores text (γ 0 ≈ γ 1)
  ft::train(teacher);
  ft::TrainerConfig per_branch = student_config(dir);
  per_branch.text_drop = 0.3;
  ft::train(per_branch);
  ft::TrainerConfig guided = per_branch;
  guided.model = (dir / "guided.ftm").string();
  guided.distill_guidance = 3.0;
  guided.steps = 600;  // γ is a new input to learn (the per-branch student drifts away by 600: 0.35)
  ft::train(guided);

  constexpr double kGamma = 2.5;
  const torch::Tensor reference = guided_samples(teacher.model, 50, kGamma);
  const double spread = (reference - guided_samples(teacher.model, 50, 1.0)).abs().mean().item<double>();
  const double teacher_error = (guided_samples(teacher.model, 3, kGamma) - reference).abs().mean().item<double>();
  const double per_branch_error = (guided_samples(per_branch.model, 3, kGamma) - reference).abs().mean().item<double>();
  const double guided_error = (guided_samples(guided.model, 3, kGamma) - reference).abs().mean().item<double>();
  std::printf("[ distill ] γ %.1f, mean abs distance to the teacher's 50-step guided samples at 3 steps: teacher "
              "%.4f, per-branch student %.4f, guided student %.4f (the teacher's γ 2.5 against its γ 1: %.4f)\n",
              kGamma, teacher_error, per_branch_error, guided_error, spread);
  // Measured (seeded): teacher 0.224, per-branch 0.160, guided 0.114; γ changes the teacher by 0.29.
  // With γ entering token 0 only, the guided student needed 900 steps to reach 0.144.
  EXPECT_GT(spread, 0.1);  // guidance changes the teacher's motion: the comparison means something
  EXPECT_LT(guided_error, 0.8 * per_branch_error);

  const ft::ModelBundle stored = ft::load_model(guided.model);
  EXPECT_EQ(stored.config.guidance_max, 3.0);
  EXPECT_EQ(stored.card["distillation"]["guidance"]["gamma_max"], 3.0);
  ft::TrainerConfig other_range = guided;  // its γ range is part of what it is
  other_range.distill_guidance = 2.0;
  other_range.steps = 610;
  ft_test::expect_error([&] { ft::train(other_range); }, "is a guided student for γ up to 3: resume it with --distill-guidance 3");
  ft::TrainerConfig from_student = guided;  // a guided student is no teacher
  from_student.model = (dir / "grandchild.ftm").string();
  from_student.distill_from = guided.model;
  ft_test::expect_error([&] { ft::train(from_student); }, "it is itself a guided student");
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
