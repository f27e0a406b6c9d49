// The trainer tests' tiny dataset: three 40-row sine clips of 659-d motion, each with its own constant
// "speech" indicator, and a tiny model config that learns them in seconds (test_trainer.cc,
// test_distillation.cc).
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "freetalker/data/training_dataset.h"
#include "freetalker/train/trainer.h"

namespace ft_test::sine {

namespace fs = std::filesystem;

constexpr int kRows = 40;
// Tiny condition sizes keep the test fast; a new model takes its feature sizes from the dataset.
constexpr int kAudioDim = 8, kTextDim = 8;

// Clip k: sinusoids over time with a per-dimension phase; clip 0 oscillates twice as fast and with a
// larger swing, so the three clips are far apart in normalised space.
inline ft::MatrixF sine_clip(int k, int motion_dim) {
  const double frequency = k == 0 ? 2.0 : 1.0, amplitude = k == 0 ? 1.5 : 1.0, phase = 2.1 * k;
  ft::MatrixF m(kRows, motion_dim);
  for (int r = 0; r < kRows; ++r)
    for (int d = 0; d < motion_dim; ++d)
      m(r, d) = static_cast<float>(0.1 * (d % 7) + amplitude * std::sin(2 * M_PI * frequency * r / kRows + phase + 0.37 * d));
  return m;
}

// Clip k's "speech": audio channels 2k and 2k + 1 on. Each clip has its own condition, so the model
// must learn to follow it (a sample conditioned on clip k's audio should reproduce clip k).
inline torch::Tensor clip_audio(int k) {
  torch::Tensor audio = torch::zeros({kRows, kAudioDim});
  audio.narrow(1, 2 * k, 2).fill_(1.0);
  return audio;
}

// 3 clips of 659-d motion; clip 0 is source "speech", clips 1 and 2 "text", weighted 1 : 2 so each
// clip is drawn a third of the time. `captions` adds 2 text embeddings per clip; `silent_text_clips`
// leaves clips 1 and 2 without speech, so only their text tells them apart.
inline ft::TrainingDataset write_sine_dataset(const fs::path& dir, bool captions = false, int text_dim = kTextDim,
                                              bool silent_text_clips = false) {
  ft::TrainingDataset data;
  data.audio_dim = kAudioDim;
  data.text_dim = text_dim;
  for (int k = 0; k < 3; ++k) {
    ft::DatasetClip clip;
    clip.id = "sine" + std::to_string(k);
    clip.source = k == 0 ? "speech" : "text";
    clip.split = "train";
    clip.motion = sine_clip(k, data.motion_dim);
    const torch::Tensor audio = silent_text_clips && k > 0 ? torch::zeros({kRows, kAudioDim}) : clip_audio(k);
    clip.audio = Eigen::Map<const ft::MatrixF>(audio.data_ptr<float>(), kRows, kAudioDim);
    if (captions) {
      clip.text = ft::MatrixF::Constant(2, data.text_dim, 0.5f * static_cast<float>(k));
      clip.captions = {"first caption", "second caption"};
    }
    data.clips.push_back(clip);
    ft::TrainingDataset::write_clip(dir.string(), clip);
  }
  data.source_weights = {{"speech", 1.0}, {"text", 2.0}};
  data.compute_stats();
  data.write_stats(dir.string());
  ft::TrainingDataset::write_manifest(dir.string(), data);
  return data;
}

inline ft::TrainerConfig tiny_config(const fs::path& dir) {
  ft::TrainerConfig config;
  config.dataset = (dir / "data").string();
  config.model = (dir / "model.ftm").string();
  config.denoiser.latent_dim = 32;
  config.denoiser.layers = 2;
  config.denoiser.heads = 2;
  config.denoiser.ff_dim = 64;
  config.denoiser.max_frames = kRows;
  config.denoiser.diffusion_steps = 100;  // fewer steps: every timestep is seen often in a short run
  config.window = kRows;
  config.batch = 8;
  config.log_every = 10;
  config.checkpoint_every = 0;
  config.device = "cpu";
  config.threads = 1;  // on a busy machine more threads only spin against each other
  config.seed = 3;
  // The sine clips' "audio" is a constant indicator per clip, not speech: standardising it over a
  // window (the default for speech, SpeechModelView below) would leave nothing to tell clips apart.
  config.speech_normalization = "none";
  return config;
}

}  // namespace ft_test::sine
