// The training-dataset format (DESIGN §10) that converters write and `freetalker train` reads.
//
//   DIR/dataset.json   {"format": "freetalker-dataset", "version": 1, "fps": 20,
//                       "motion_dim": 659, "audio_dim": 1133, "text_dim": 512,
//                       "source_weights": {"beat2": 0.5, "synthetic": 0.5},      (optional; default equal)
//                       "audio_features": {...AudioFeatureConfig...},            (optional; default settings)
//                       "clips": [{"id": "2_scott_0_1_1", "source": "beat2", "split": "train",
//                                  "motion": "motion/2_scott_0_1_1.npy",          T × 659 float32
//                                  "audio": "audio/2_scott_0_1_1.npy",            T × 1133, optional
//                                  "text": "text/2_scott_0_1_1.npy",              K × 512, optional
//                                  "captions": ["a man talks and gestures"]}]}    optional
//   DIR/stats/mean.npy, DIR/stats/std.npy   659 each, over the train split (std floored at 1e-3)
//
// Audio rows are aligned with motion rows (row k of both describe the same 20 fps frame). `text` holds
// one precomputed embedding per caption (e.g. from an exported CLIP tower); clips without it are
// trained with the null text ∅. Paths are relative to DIR.
//
//   ft::TrainingDataset data = ft::TrainingDataset::load("data/beat2-20fps");   // validates every clip
//   std::mt19937_64 rng(10);
//   ft::TrainingWindow w = data.sample_window(rng, 180, /*text_drop=*/0.1);   // clip, start, length, caption
//
// Writing one (converters, tests): fill clips, call write_clip for each, compute_stats, write_stats and
// write_manifest. Unknown keys in dataset.json are an error, so typos never pass silently.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/conditions/audio_features.h"

namespace ft {

struct DatasetClip {
  std::string id, source, split;
  MatrixF motion;                  // T × motion_dim
  MatrixF audio;                   // T × audio_dim, or empty
  MatrixF text;                    // K × text_dim, or empty
  std::vector<std::string> captions;
  // Paths relative to the dataset directory, as in dataset.json. load() fills them; when empty,
  // write_manifest/write_clip use motion/<id>.npy, audio/<id>.npy and text/<id>.npy (the last two only
  // for clips that have audio or text).
  std::string motion_file, audio_file, text_file;
};

struct TrainingWindow {
  int clip = 0;         // index into clips
  int start = 0;        // first row
  int length = 0;       // valid rows (≤ window)
  int caption = -1;     // text row / caption index, −1 = ∅
};

struct TrainingDataset {
  std::string root;
  int fps = 20, motion_dim = 659, audio_dim = 1133, text_dim = 512;
  std::vector<DatasetClip> clips;
  std::map<std::string, double> source_weights;
  std::vector<float> mean, std;
  // The settings the audio rows were computed with (dataset.json "audio_features", optional); a model
  // trained on the data stores them so generation computes speech features the same way.
  AudioFeatureConfig audio_features;

  // Validates dataset.json and every clip's files, reads the arrays of `split` only ("train", "val",
  // "test" or "all"); source_weights come back normalised over the sources present in the split.
  // Throws ft::Error naming the file and the clip id.
  static TrainingDataset load(const std::string& dir, const std::string& split = "train");
  static void write_manifest(const std::string& dir, const TrainingDataset& manifest_only);  // for converters/tests
  // The clip's arrays as float32 .npy files under dir (folders created).
  static void write_clip(const std::string& dir, const DatasetClip& clip);
  // stats/mean.npy and stats/std.npy from `mean` and `std`.
  void write_stats(const std::string& dir) const;
  // mean and std over every row of the clips of `split` ("all" = every clip), std floored at 1e-3.
  void compute_stats(const std::string& split = "train");
  // mean and std as training sees the loaded clips: each row weighted by how often sample_window(window)
  // covers it — its source's weight / the source's clip count × min(rows, window) / rows. Row-weighted
  // stats let a small, heavily drawn source (one real clip drawn for a fifth of the windows) sit at 6σ
  // in normalised space (docs/MODEL.md, "Diagnosis"); these do not. Std floored at 1e-3. Writes into
  // out_mean/out_std (the dataset's own stats stay as stored).
  void compute_window_stats(int window, std::vector<float>& out_mean, std::vector<float>& out_std) const;
  // A random window: source by weight, clip uniformly within the source, start uniformly (windows of
  // clips shorter than `window` are the whole clip); caption uniformly among the clip's text rows (or its
  // captions when it has no text rows), replaced by ∅ with probability text_drop. Uses only the engine's raw draws, so a seed gives the
  // same windows with any standard library.
  TrainingWindow sample_window(std::mt19937_64& rng, int window, double text_drop) const;
  double total_minutes() const;
};

}  // namespace ft
