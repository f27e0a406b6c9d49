// Realism on speech the model never saw (issue 16's user-level check): what `freetalker eval --speech
// DIR` runs. Every wav in a folder is generated as an audio-only timeline (γ 0, the first
// `max_seconds`, a few seeds) and measured like real BEAT2 motion on its own speech, so the numbers read
// as ratios to a person talking.
//
//   ft::SpeechRealismConfig config;  config.speech_dir = "../shared/data/beat/wav";
//   ft::TrainingDataset real = ft::TrainingDataset::load("data/default", "all");   // its beat2 clips
//   nlohmann::json r = ft::speech_realism(config, real, {ft::model_subject(...)}, progress);
//   r["subjects"]["model"]["mean"]["body_speed_ratio"];   // 1 = like the real motion
//
// Per motion (SMPL-X joints at 20 fps; body = joints 0–21, hands = 25–54; speed = |p_{t+1} − p_t| · fps):
//   body_speed, hand_speed   median over (frame, joint) samples, m/s
//   body_acceleration        mean |second difference| · fps² over body samples, m/s²
//   body_jerk                mean |third difference| · fps³ over body samples, m/s³
//   fast_frames              share of frames where any of the 55 joints moves faster than 5 m/s
//   beat_consistency         motion_metrics.h's score against the speech's onsets (high by chance:
//                            how high depends on the recording's onset density)
//   beat_alignment           motion_metrics.h's: that score minus its mean over circularly shifted
//                            onsets, so ≈ 0 for motion that ignores the speech, on any recording
//   energy_follow            Pearson r between speech energy (the energy feature) and body + hand mean
//                            joint speed, both averaged over a sliding 1-s window: does the motion
//                            grow with the voice?
// The reference is every clip of `reference_source` in the dataset (real motion with its own speech);
// each subject gets per-file values, their mean, the ratios of the mean to the reference's, and a
// `targets` block with issue 16's bars (speeds within 0.5–2×, jerk ≤ 2×, fast frames ≤ 1 %, beat
// consistency ≥ reference − 0.02, read literally and as beat alignment ≥ reference − 0.02: the reference
// hears other speech, so only the alignment compares like with like).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/types.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/eval/evaluation.h"

namespace ft {

struct SpeechRealismConfig {
  std::string speech_dir;                   // *.wav (any rate; decoded to 16 kHz mono)
  double max_seconds = 30;                  // of each file, from its start
  std::vector<std::uint64_t> seeds = {0, 1};
  std::string reference_source = "beat2";   // real motion with its own speech, in the dataset
  void validate() const;                    // throws ft::Error naming the field
};

struct SpeechMotionMetrics {
  double body_speed = 0, hand_speed = 0, body_acceleration = 0, body_jerk = 0, fast_frames = 0;
  double beat_consistency = 0, beat_alignment = 0, energy_follow = 0;
  nlohmann::json to_json() const;
};

// positions: frames × 165 at 20 fps; speech: the same frames' 1133 audio features (rows beyond the
// motion are ignored); onsets in seconds.
SpeechMotionMetrics measure_speech_motion(const Matrix& positions, const MatrixF& speech, const std::vector<double>& onsets);

nlohmann::json speech_realism(const SpeechRealismConfig& config, const TrainingDataset& reference,
                              const std::vector<EvalSubject>& subjects,
                              const std::function<void(const EvalProgress&)>& progress = {},
                              const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
