// The trainer (DESIGN §10): it learns a tiny synthetic dataset, resumes, checkpoints on cancel, is seeded.
#include "freetalker/train/trainer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "freetalker/base/error.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/engine/text_encoder.h"
#include "engine/tiny_clip.h"
#include "test_support.h"
#include "train/sine_dataset.h"

namespace {

namespace fs = std::filesystem;
using namespace ft_test::sine;

double mean(const std::vector<double>& values, std::size_t from, std::size_t to) {
  double sum = 0;
  for (std::size_t i = from; i < to; ++i) sum += values[i];
  return sum / static_cast<double>(to - from);
}

// Mean absolute error (normalised space) of a sample to each training clip.
std::vector<double> distances(const torch::Tensor& sample, const std::vector<torch::Tensor>& clips) {
  std::vector<double> out;
  for (const auto& clip : clips) out.push_back((sample - clip).abs().mean().item<double>());
  return out;
}

// Sample k is conditioned on clip k's audio, with ∅ text; DDIM, 20 steps, fixed seed.
torch::Tensor draw_samples(ft::Denoiser net) {
  net->eval();
  const ft::DenoiserConfig& config = net->config();
  const torch::Tensor audio = torch::stack({clip_audio(0), clip_audio(1), clip_audio(2)});
  ft::GuidedConditions conditions{torch::zeros({3, config.text_dim}), std::vector<bool>(3, false), audio,
                                  std::vector<double>(3, 0.0)};
  ft::SamplerConfig sampler;
  sampler.steps = 20;
  sampler.method = ft::SamplerMethod::ddim;
  sampler.seed = 11;
  return ft::sample(ft::guided_predictor(net, conditions), {3, kRows, config.motion_dim},
                    ft::NoiseSchedule::cosine(config.diffusion_steps), sampler);
}

// Mean over the samples of the error to the nearest training clip (the window = the whole clip).
double nearest_clip_error(const torch::Tensor& samples, const std::vector<torch::Tensor>& clips) {
  double total = 0;
  for (int64_t i = 0; i < samples.size(0); ++i) {
    const std::vector<double> d = distances(samples[i], clips);
    total += *std::min_element(d.begin(), d.end());
  }
  return total / static_cast<double>(samples.size(0));
}

TEST(Trainer, LearnsTinySineDataset) {
  const fs::path dir = ft_test::scratch_dir();
  const ft::TrainingDataset data = write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 800;
  config.learning_rate = 1e-3;     // the tiny model learns in seconds; the 2e-4 default suits long runs
  config.denoiser.dropout = 0.0;   // memorising three clips: dropout only slows it down
  config.text_drop = 0.0;
  int progress_calls = 0;
  const auto started = std::chrono::steady_clock::now();
  const ft::TrainingReport report = ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) return;
    ++progress_calls;
    EXPECT_EQ(p.total, 800);
    EXPECT_GT(p.steps_per_second, 0);
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(report.steps_done, 800);
  EXPECT_FALSE(report.cancelled);
  EXPECT_EQ(report.device, "cpu");
  ASSERT_EQ(report.losses.size(), 80u);
  EXPECT_EQ(progress_calls, 80);
  const double first = mean(report.losses, 0, 8), last = mean(report.losses, 72, 80);
  std::printf("[ trainer ] 800 steps in %.1f s; loss mean of first 10%% %.4f, last 10%% %.4f\n", seconds, first, last);
  EXPECT_LT(last, 0.5 * first);

  const ft::ModelBundle trained = ft::load_model(config.model);
  EXPECT_EQ(trained.training["step"], 800);
  EXPECT_EQ(trained.training["losses"].size(), 80u);
  EXPECT_EQ(trained.training["config"]["loss"], "huber");
  EXPECT_EQ(trained.training["device"], "cpu");
  EXPECT_TRUE(torch::allclose(trained.mean, torch::tensor(data.mean)));
  EXPECT_EQ(trained.config.audio_dim, kAudioDim);  // feature sizes come from the dataset

  std::vector<torch::Tensor> clips;
  for (const auto& clip : data.clips) {
    const torch::Tensor motion = torch::from_blob(const_cast<float*>(clip.motion.data()), {kRows, data.motion_dim}).clone();
    clips.push_back((motion - trained.mean) / trained.std);
  }
  const ft::ModelBundle untrained = ft::ModelBundle::create(trained.config, config.seed);
  const torch::Tensor samples = draw_samples(trained.denoiser);
  const double trained_error = nearest_clip_error(samples, clips);
  const double untrained_error = nearest_clip_error(draw_samples(untrained.denoiser), clips);
  std::printf("[ trainer ] nearest-clip mean abs error (normalised): trained %.4f, untrained %.4f\n", trained_error,
              untrained_error);
  EXPECT_LT(trained_error, 0.5 * untrained_error);
  for (int k = 0; k < 3; ++k) {  // and each sample follows its audio: nearest to its own clip
    const std::vector<double> d = distances(samples[k], clips);
    std::printf("[ trainer ] sample %d (clip %d's audio): distances %.3f %.3f %.3f\n", k, k, d[0], d[1], d[2]);
    EXPECT_EQ(std::min_element(d.begin(), d.end()) - d.begin(), k);
  }
}

// A new model records how it saw speech, and generation reads it from there (conditions.cc).
TEST(Trainer, SpeechModelViewIsStoredInTheModel) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 2;
  config.speech_normalization = ft::TrainerConfig{}.speech_normalization;  // the default
  ft::train(config);
  EXPECT_EQ(ft::load_model(config.model).audio.normalization, "span");
  fs::remove(config.model);
  config.speech_normalization = "none";
  ft::train(config);
  EXPECT_EQ(ft::load_model(config.model).audio.normalization, "none");
  config.speech_normalization = "per-file";
  ft_test::expect_error([&] { config.validate(); }, "speech_normalization");
}

TEST(Trainer, SameSeedGivesIdenticalWeights) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 5;
  ft::train(config);
  config.model = (dir / "again.ftm").string();
  ft::train(config);
  config.model = (dir / "other-seed.ftm").string();
  config.seed = 4;
  ft::train(config);
  const ft::ModelBundle a = ft::load_model((dir / "model.ftm").string()), b = ft::load_model((dir / "again.ftm").string()),
                        c = ft::load_model((dir / "other-seed.ftm").string());
  const auto pa = a.denoiser->named_parameters(), pb = b.denoiser->named_parameters(), pc = c.denoiser->named_parameters();
  bool any_differs = false;
  for (const auto& item : pa) {
    EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
    any_differs = any_differs || !torch::equal(item.value(), pc[item.key()]);
  }
  EXPECT_TRUE(any_differs);
}

TEST(Trainer, ResumesFromTheStoredStep) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 5;
  config.log_every = 1;
  EXPECT_EQ(ft::train(config).steps_done, 5);
  const ft::ModelBundle first = ft::load_model(config.model);
  EXPECT_EQ(first.training["step"], 5);

  config.steps = 10;
  config.denoiser.latent_dim = 64;  // ignored on resume: the stored network shape wins
  int first_event_step = -1;
  const ft::TrainingReport report = ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) first_event_step = p.step;
  });
  EXPECT_EQ(first_event_step, 5);
  EXPECT_EQ(report.start_step, 5);
  EXPECT_EQ(report.steps_done, 10);
  EXPECT_EQ(report.losses.size(), 10u);  // the history carries on
  const ft::ModelBundle resumed = ft::load_model(config.model);
  EXPECT_EQ(resumed.training["step"], 10);
  EXPECT_EQ(resumed.config.latent_dim, 32);
  EXPECT_EQ(resumed.training["losses"].size(), 10u);

  // Already there: nothing runs and the file is left alone.
  const auto written = fs::last_write_time(config.model);
  const ft::TrainingReport idle = ft::train(config);
  EXPECT_EQ(idle.steps_done, 10);
  EXPECT_EQ(idle.start_step, 10);
  EXPECT_EQ(fs::last_write_time(config.model), written);
}

// --noise-shift on a resumed model retunes it: same weights, the new schedule from this step on, the
// change kept in the training record through later runs; 0 keeps whatever the model has.
TEST(Trainer, ResumingWithANoiseShiftRetunesTheModelAndRecordsWhen) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 5;
  ft::train(config);
  const ft::ModelBundle plain = ft::load_model(config.model);
  EXPECT_EQ(plain.config.noise_shift, 1.0);

  config.steps = 8;
  config.noise_shift = 4.0;
  config.learning_rate = 1e-12;  // the weights stay put (to rounding) so the retune alone shows
  ft::train(config);
  const ft::ModelBundle shifted = ft::load_model(config.model);
  EXPECT_EQ(shifted.config.noise_shift, 4.0);
  EXPECT_TRUE(torch::allclose(shifted.denoiser->named_parameters()["motion_out.weight"],
                              plain.denoiser->named_parameters()["motion_out.weight"], 0, 1e-6));
  ASSERT_EQ(shifted.training["schedule_changes"].size(), 1u);
  EXPECT_EQ(shifted.training["schedule_changes"][0]["step"], 5);
  EXPECT_EQ(shifted.training["schedule_changes"][0]["noise_shift_to"], 4.0);
  EXPECT_EQ(shifted.training["config"]["noise_shift"], 4.0);

  config.steps = 10;
  config.noise_shift = 0.0;
  ft::train(config);
  const ft::ModelBundle later = ft::load_model(config.model);
  EXPECT_EQ(later.config.noise_shift, 4.0);
  EXPECT_EQ(later.training["schedule_changes"].size(), 1u);

  config.noise_shift = 0.5;
  ft_test::expect_error([&] { ft::train(config); }, "noise_shift");
}

// A resumed model asked for a text gain is regrown to it as the same function; the record keeps when.
TEST(Trainer, ResumingWithATextGainRegrowsTheModelAndRecordsIt) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 4;
  ft::train(config);
  const ft::ModelBundle plain = ft::load_model(config.model);
  EXPECT_EQ(plain.config.text_gain, 1.0);

  config.steps = 6;
  config.text_gain = 8.0;
  config.learning_rate = 1e-12;  // the weights stay put (to rounding) so the regrowing alone shows
  ft::train(config);
  const ft::ModelBundle gained = ft::load_model(config.model);
  EXPECT_EQ(gained.config.text_gain, 8.0);
  const torch::Tensor before = plain.denoiser->named_parameters()["text_in.weight"];
  EXPECT_TRUE(torch::allclose(gained.denoiser->named_parameters()["text_in.weight"] * 8.0, before, 1e-5, 1e-6));
  ASSERT_EQ(gained.training["text_gain_changes"].size(), 1u);
  EXPECT_EQ(gained.training["text_gain_changes"][0]["step"], 4);
  EXPECT_EQ(gained.training["text_gain_changes"][0]["text_gain_to"], 8.0);

  config.steps = 7;
  config.text_gain = 0.0;
  ft::train(config);
  EXPECT_EQ(ft::load_model(config.model).config.text_gain, 8.0);
  config.text_gain = -2.0;
  ft_test::expect_error([&] { ft::train(config); }, "text_gain");
}

// x̂0 of two fixed sine-dataset inputs, at a quiet and a noisy timestep.
torch::Tensor probe_prediction(ft::ModelBundle& model) {
  torch::manual_seed(3);
  const torch::Tensor x_t = torch::randn({2, kRows, model.config.motion_dim});
  const torch::Tensor t = torch::tensor({3, 90}, torch::kLong);
  const torch::Tensor text = torch::zeros({2, model.config.text_dim});
  const torch::Tensor audio = torch::stack({clip_audio(0), clip_audio(1)});
  torch::NoGradGuard no_grad;
  return model.denoiser->forward(x_t, t, text, audio);
}

// A resumed model asked for the output skip is grown with it at zero, the same function; the record
// keeps when, later runs keep the skip (and train it), and another gain is the same function again.
TEST(Trainer, ResumingWithTheOutputSkipGrowsItShutAndRecordsIt) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 4;
  ft::train(config);
  ft::ModelBundle plain = ft::load_model(config.model);
  EXPECT_EQ(plain.config.output_skip, 0);

  config.steps = 6;
  config.output_skip = 8.0;
  config.learning_rate = 1e-12;  // the weights stay put (to rounding) so the growing alone shows
  ft::train(config);
  ft::ModelBundle grown = ft::load_model(config.model);
  EXPECT_EQ(grown.config.output_skip, 8.0);
  EXPECT_LT(grown.denoiser->named_parameters()["skip.weight"].abs().max().item<double>(), 1e-9);  // 0 + lr 1e-12
  EXPECT_TRUE(torch::allclose(probe_prediction(grown), probe_prediction(plain), 1e-4, 1e-5));
  ASSERT_EQ(grown.training["output_skip_changes"].size(), 1u);
  EXPECT_EQ(grown.training["output_skip_changes"][0]["step"], 4);

  config.steps = 12;
  config.output_skip = 0.0;
  config.learning_rate = 1e-3;
  ft::train(config);
  ft::ModelBundle later = ft::load_model(config.model);
  EXPECT_EQ(later.config.output_skip, 8.0);
  EXPECT_EQ(later.training["output_skip_changes"].size(), 1u);
  EXPECT_GT(later.denoiser->named_parameters()["skip.weight"].abs().max().item<double>(), 1e-6);

  const torch::Tensor trained = probe_prediction(later);
  later.set_output_skip(2.0);
  EXPECT_EQ(later.config.output_skip, 2.0);
  EXPECT_TRUE(torch::allclose(probe_prediction(later), trained, 1e-4, 1e-5));
  config.output_skip = -1.0;
  ft_test::expect_error([&] { ft::train(config); }, "output_skip");
}

TEST(Trainer, ResumeRejectsADatasetOfOtherDims) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 1;
  ft::train(config);
  write_sine_dataset(dir / "narrow", false, 16);
  config.dataset = (dir / "narrow").string();
  config.steps = 2;
  try {
    ft::train(config);
    FAIL() << "expected an error";
  } catch (const ft::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("model.ftm"), std::string::npos) << message;
    EXPECT_NE(message.find("text_dim is 8"), std::string::npos) << message;
  }
}

TEST(Trainer, CancelSavesACheckpoint) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 100;
  config.log_every = 1;
  std::atomic<bool> cancel{false};
  const ft::TrainingReport report = ft::train(
      config, [&](const ft::TrainingProgress& p) { if (p.step == 3) cancel = true; }, &cancel);
  EXPECT_TRUE(report.cancelled);
  EXPECT_EQ(report.steps_done, 3);
  ASSERT_TRUE(fs::exists(config.model));
  EXPECT_EQ(ft::load_model(config.model).training["step"], 3);
}

// A run that stops off a multiple of log_every logs its short last interval, so the loss curve of a
// model trained in phases can only be drawn on the right steps if the record keeps them; one written
// before they were kept stays without them rather than with guessed ones.
TEST(Trainer, TheTrainingRecordKeepsTheStepOfEveryLoggedLossAcrossResumes) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.log_every = 2;
  config.steps = 5;
  ft::train(config);
  config.steps = 8;
  ft::train(config);
  ft::ModelBundle model = ft::load_model(config.model);
  EXPECT_EQ(model.training["loss_steps"].get<std::vector<int>>(), (std::vector<int>{2, 4, 5, 6, 8}));
  EXPECT_EQ(model.training["losses"].size(), 5u);

  model.training.erase("loss_steps");  // a record from before the steps were kept
  ft::save_model(config.model, model);
  config.steps = 10;
  ft::train(config);
  const ft::ModelBundle later = ft::load_model(config.model);
  EXPECT_EQ(later.training["losses"].size(), 6u);
  EXPECT_FALSE(later.training.contains("loss_steps"));
}

TEST(Trainer, UsesAudioAndTextAndCheckpointsPeriodically) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data", true);
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 6;
  config.log_every = 3;
  config.checkpoint_every = 2;
  config.loss = ft::TrainingLoss::mse;
  config.window = 25;  // shorter than the clips: random starts
  std::vector<int> checkpoints;
  const ft::TrainingReport report = ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.checkpoint) checkpoints.push_back(p.step);
  });
  EXPECT_EQ(checkpoints, (std::vector<int>{2, 4, 6}));
  ASSERT_EQ(report.losses.size(), 2u);
  for (double loss : report.losses) EXPECT_TRUE(std::isfinite(loss));
  EXPECT_EQ(ft::load_model(config.model).training["config"]["window"], 25);
}

// Two text clips that differ only in their captions (no audio): clip k is sine_clip(k + 1).
ft::TrainingDataset write_two_caption_dataset(const fs::path& dir, int text_dim) {
  ft::TrainingDataset data;
  data.audio_dim = kAudioDim;
  data.text_dim = text_dim;
  const std::vector<std::vector<std::string>> captions = {{"a person raises both hands", "someone lifts the arms"},
                                                          {"the speaker walks in a circle", "a man circles around"}};
  for (int k = 0; k < 2; ++k) {
    ft::DatasetClip clip;
    clip.id = "text" + std::to_string(k);
    clip.source = "text";
    clip.split = "train";
    clip.motion = sine_clip(k + 1, data.motion_dim);
    clip.captions = captions[std::size_t(k)];
    data.clips.push_back(clip);
    ft::TrainingDataset::write_clip(dir.string(), clip);
  }
  data.source_weights = {{"text", 1.0}};
  data.compute_stats();
  data.write_stats(dir.string());
  ft::TrainingDataset::write_manifest(dir.string(), data);
  return data;
}

// Sample k is prompted by prompts[k] (γ 1, no audio); expects it nearest to clip k, at under half the
// distance to the other clip.
void expect_prompts_bring_back_their_clips(const ft::ModelBundle& model, ft::TextEncoder& text, const ft::TrainingDataset& data,
                                           const std::vector<std::string>& prompts) {
  ft::Denoiser net = model.denoiser;
  net->eval();
  const ft::DenoiserConfig& c = net->config();
  ft::GuidedConditions conditions{text.encode(prompts), {true, true}, torch::zeros({2, kRows, c.audio_dim}), {1.0, 1.0}};
  ft::SamplerConfig sampler;
  sampler.steps = 20;
  sampler.method = ft::SamplerMethod::ddim;
  sampler.seed = 4;
  const torch::Tensor samples = ft::sample(ft::guided_predictor(net, conditions), {2, kRows, c.motion_dim},
                                           ft::NoiseSchedule::cosine(c.diffusion_steps), sampler);
  const torch::Tensor mean = model.mean.view({1, -1}), std = model.std.view({1, -1});
  std::vector<torch::Tensor> clips;
  for (const auto& clip : data.clips)
    clips.push_back((torch::from_blob(const_cast<float*>(clip.motion.data()), {kRows, c.motion_dim}).clone() - mean) / std);
  for (int k = 0; k < 2; ++k) {
    const std::vector<double> d = distances(samples[k], clips);
    std::printf("[ trainer ] \"%s\": distance to clip 0 %.3f, clip 1 %.3f\n", prompts[std::size_t(k)].c_str(), d[0], d[1]);
    EXPECT_LT(d[std::size_t(k)], 0.5 * d[std::size_t(1 - k)]) << prompts[std::size_t(k)];
  }
}

// The builtin text encoder trains jointly: two clips that differ only in their captions (no audio) must
// come back from their prompts — including a phrasing with other inflections of the same words.
TEST(Trainer, TrainsTheBuiltinTextEncoderJointly) {
  const fs::path dir = ft_test::scratch_dir();
  const ft::TrainingDataset data = write_two_caption_dataset(dir / "data", 16);

  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 800;
  config.learning_rate = 1e-3;  // as in LearnsTinySineDataset
  config.denoiser.dropout = 0.0;
  config.text_drop = 0.1;
  config.builtin_text.embed_dim = 16;
  config.builtin_text.hidden_dim = 32;
  config.builtin_text.hash_buckets = 8;
  std::string reported;
  ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) reported = p.text_encoder;
  });
  EXPECT_EQ(reported, "builtin");

  ft::ModelBundle model = ft::load_model(config.model);
  ASSERT_EQ(model.text_encoder["type"], "builtin");
  ft::TextEncoder text = ft::TextEncoder::from_bundle(model, dir.string());
  EXPECT_EQ(text.unknown_words("a person raised both hands slowly"), std::vector<std::string>{"slowly"});
  expect_prompts_bring_back_their_clips(model, text, data, {"a person raised both hands", "the speaker walking in a circle"});
  // Resuming keeps the encoder (and its vocabulary) rather than building a new one.
  config.steps = 810;
  ft::train(config);
  EXPECT_EQ(ft::load_model(config.model).text_encoder["vocabulary"], model.text_encoder["vocabulary"]);
  config.text_encoder = "none";
  EXPECT_THROW(ft::train(config), ft::Error);
}

// A frozen pretrained encoder: the model follows prompts it never saw in training when they paraphrase
// a training caption, the caption table is cached beside the dataset, and the model lists its captions.
TEST(Trainer, FrozenMiniLmEncoderFollowsUnseenParaphrases) {
  const fs::path dir = ft_test::scratch_dir();
  const ft::TrainingDataset data = write_two_caption_dataset(dir / "data", kTextDim);  // text_dim becomes 384

  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 800;
  config.learning_rate = 1e-3;
  config.denoiser.dropout = 0.0;
  config.text_encoder = "minilm";
  std::string reported, note;
  ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) reported = p.text_encoder, note = p.text_note;
  });
  EXPECT_EQ(reported, "minilm");
  EXPECT_NE(note.find("0 cached, 4 computed"), std::string::npos) << note;
  EXPECT_TRUE(fs::exists(dir / "data" / "caption_embeddings" / "minilm-all-MiniLM-L6-v2.npy"));

  const ft::ModelBundle model = ft::load_model(config.model);
  EXPECT_EQ(model.text_encoder["type"], "minilm");
  EXPECT_EQ(model.config.text_dim, 384);
  EXPECT_EQ(model.training["captions"].size(), 4u);
  ft::TextEncoder text = ft::TextEncoder::from_bundle(model, dir.string());
  // Neither phrasing is a training caption.
  expect_prompts_bring_back_their_clips(model, text, data, {"lifts both hands up high", "circles around the stage"});
  // Resuming (auto) keeps the encoder and reads every caption from the cache.
  config.steps = 810;
  config.text_encoder = "auto";
  ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) reported = p.text_encoder, note = p.text_note;
  });
  EXPECT_EQ(reported, "minilm");
  EXPECT_NE(note.find("4 cached, 0 computed"), std::string::npos) << note;
  config.text_encoder = "builtin";
  ft_test::expect_error([&] { ft::train(config); }, "cannot resume");
}

// A CLIP tower is frozen the same way: captions embedded once into a cached table, the model records the
// tower, and training without the tower's files is refused by name.
TEST(Trainer, ClipTowerReadsTheCaptionsLikeAnyFrozenEncoder) {
  const fs::path dir = ft_test::scratch_dir();
  write_two_caption_dataset(dir / "data", kTextDim);
  const ft_test::TinyClip clip = ft_test::write_tiny_clip(dir, 24);
  ft::TrainerConfig config = tiny_config(dir);
  config.steps = 3;
  config.text_encoder = "clip";
  ft_test::expect_error([&] { ft::train(config); }, "clip_tower");
  config.clip_tower = clip.tower;
  config.clip_bpe = clip.bpe;
  std::string reported, note;
  ft::train(config, [&](const ft::TrainingProgress& p) {
    if (p.starting) reported = p.text_encoder, note = p.text_note;
  });
  EXPECT_EQ(reported, "clip");
  EXPECT_NE(note.find("0 cached, 4 computed"), std::string::npos) << note;
  const ft::ModelBundle model = ft::load_model(config.model);
  EXPECT_EQ(model.text_encoder["type"], "clip");
  EXPECT_EQ(model.config.text_dim, 24);
  ft::TextEncoder text = ft::TextEncoder::from_bundle(model, dir.string());
  EXPECT_EQ(text.encode({"a person raises both hands"}).size(1), 24);
}

TEST(Trainer, ConfigAndDeviceErrorsAreClear) {
  const fs::path dir = ft_test::scratch_dir();
  write_sine_dataset(dir / "data");
  ft::TrainerConfig config = tiny_config(dir);
  config.window = kRows + 1;
  EXPECT_THROW(ft::train(config), ft::Error);
  config = tiny_config(dir);
  config.device = "tpu";
  EXPECT_THROW(ft::train(config), ft::Error);
  config = tiny_config(dir);
  config.dataset = (dir / "missing").string();
  EXPECT_THROW(ft::train(config), ft::Error);
  EXPECT_FALSE(fs::exists(config.model));
  if (!torch::cuda::is_available()) {
    config = tiny_config(dir);
    config.device = "cuda";
    try {
      ft::train(config);
      FAIL() << "expected an error";
    } catch (const ft::Error& e) {
      EXPECT_NE(std::string(e.what()).find("CUDA is not available"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
