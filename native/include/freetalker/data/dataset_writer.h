// What every converter writes through (DESIGN §10): the training-dataset format (training_dataset.h): one clip per recording,
// 659 features at 20 fps, optional 1133 audio features, captions, source tag, 8:1:1 split by recording.
//
//   ft::ConvertOptions opt;
//   opt.output = "data/beat2-20fps";
//   opt.progress = [](const ft::ConvertProgress& p) { std::fprintf(stderr, "%d/%d %s\n", p.done, p.total, p.item.c_str()); };
//   ft::ConvertSummary s = ft::convert_beat2("BEAT2/beat_english_v2.0.0", opt);   // convert_beat2.h
//   std::puts(s.text().c_str());        // clips, minutes per split, skipped files with their reasons
//
// The converters, one header each: convert_beat2.h (BEAT2 npz + wav), convert_bvh.h (BVH retargeted to
// SMPL-X), convert_smartbody.h (SmartBody .sk/.skm), convert_asf.h (ASF/AMC: HDM05, CMU),
// convert_amass.h (AMASS + HumanML3D ranges), convert_joints.h (SMPL-X fitted to positions).
// All of them write through ft::DatasetWriter below, so every dataset has the same split rule,
// statistics, staging and summary.
//
// Rows: encode_features gives T−1 rows for T frames at 20 fps; row k describes frame k (time k/20 s),
// which is also the time of audio feature row k (audio_features.h), the pairing `freetalker generate`
// uses at inference. A clip therefore keeps min(T−1, audio rows) rows of both (no shift, unlike the
// official h5 builder's audio[1:], DESIGN notes §3.2).
//
// Every clip passes through the plausibility gate (plausibility.h: standing height, bone lengths,
// feet on the floor, joint speeds, knee direction, NaN) on the joints decoded from its features, so
// each converter gets it without code of its own. A failing clip is written and listed with its
// numbers in the summary; with `strict` it is refused instead (skipped with the gate's reason).
//
// Bad files are skipped with their reason and listed in the summary; the conversion fails only when
// nothing converted. Files are written into DIR/.convert-staging and moved into place when the run
// finishes, so a cancelled or failed run leaves DIR as it was.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/plausibility.h"
#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/data/training_dataset.h"

namespace ft {

struct ConvertProgress {
  int done = 0;         // files finished (converted or skipped)
  int total = 0;        // files to look at
  std::string item;     // the file being started, or "" when the run ends
};
using ConvertProgressCallback = std::function<void(const ConvertProgress&)>;

struct ConvertOptions {
  std::string output;                 // dataset folder (created)
  std::string source;                 // clip source tag; empty = the converter's default ("beat2", "amass", "bvh")
  std::uint64_t split_seed = 10;      // fixed: the same recordings always land in the same split
  double train_fraction = 0.8, val_fraction = 0.1;   // the rest is test
  bool audio = true;                  // compute 1133 audio features when a recording has a wav
  AudioFeatureConfig audio_features;  // stored in dataset.json so generation computes speech the same way
  // Captions for clips that have none of their own. Empty = the null text ∅ (the paper's BEAT items).
  std::vector<std::string> default_captions;
  bool append = false;                // merge into an existing DIR/dataset.json (same ids are replaced)
  bool overwrite = false;             // replace an existing dataset instead of refusing
  int min_frames = 2;                 // clips with fewer 20 fps feature rows are skipped
  bool strict = false;                // refuse clips that fail the plausibility gate instead of warning
  PlausibilityLimits plausibility;    // the gate's thresholds (plausibility.h says why each)
  ConvertProgressCallback progress;
  const std::atomic<bool>* cancel = nullptr;   // set → ft::Cancelled; DIR is left untouched
  void validate() const;              // throws ft::Error naming the bad field
};

struct SkippedFile {
  std::string file, reason;
};

struct ConvertSummary {
  std::string output;
  int recordings = 0;                          // recordings converted
  int clips = 0;                               // clips written this run
  std::map<std::string, int> clips_per_split;
  std::map<std::string, double> minutes_per_split;
  double minutes = 0;                          // of motion written this run
  int clips_with_audio = 0;
  int previous_clips = 0;                      // kept from an existing dataset (append)
  std::vector<SkippedFile> skipped;
  std::vector<std::string> notes;              // per-clip remarks (audio/motion length mismatch, ...)
  std::vector<PlausibilityReport> plausibility;  // the gate's numbers for each clip written this run
  double seconds = 0;                          // wall time
  // The multi-line summary the CLI prints: clips, splits, notes, the gate (every clip's numbers for small
  // runs, only the failing clips' for large ones), skipped files with their reasons.
  std::string text() const;
};

// Deterministic 8:1:1 assignment: the ids are sorted, shuffled by a splitmix-seeded Fisher–Yates
// (raw 64-bit draws only, so any standard library gives the same split), then the first
// round(n·train) are "train", the next round(n·val) "val", the rest "test". Small sets keep at least
// one train recording.
std::map<std::string, std::string> assign_splits(std::vector<std::string> recordings, std::uint64_t seed,
                                                 double train_fraction = 0.8, double val_fraction = 0.1);

// A clip id safe as a file name: path separators and odd characters become '_'.
std::string dataset_clip_id(const std::string& name);

// 20 fps clip → (T−1) × 659 float32 features (Y-up, 55-joint input; throws for < 2 frames).
MatrixF dataset_motion_features(const Skeleton& skeleton, const MotionClip& clip_20fps);
// The clip's 1133-d speech rows from a recording (options.audio_features); errors read "audio: …".
MatrixF dataset_audio_features(const std::string& path, const ConvertOptions& options);

// Writes clips of one converter run. Splits are fixed up front from the recording list, so statistics
// over the train split accumulate clip by clip and no clip has to stay in memory.
class DatasetWriter {
 public:
  // `recordings` are the split units (a recording may give several clips: HumanML3D ranges of one file).
  DatasetWriter(ConvertOptions options, const std::string& default_source, const std::vector<std::string>& recordings);
  ~DatasetWriter();  // removes the staging folder unless finish() ran
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  const std::string& split_of(const std::string& recording) const;
  // Writes the clip (motion required; audio trimmed with motion to the shorter of the two) after the
  // plausibility gate; throws ft::Error with the gate's numbers when it fails under options().strict.
  void add(const std::string& recording, DatasetClip clip);
  void skip(const std::string& file, const std::string& reason);  // a leading "file: " in reason is dropped
  // Runs one item's work: an ft::Error skips `item` with its message (false), a cancel propagates.
  bool attempt(const std::string& item, const std::function<void()>& work);
  void note(const std::string& remark);
  // A side file of the dataset (e.g. "transcripts/<id>.txt"), staged and moved in with the clips.
  void write_side_file(const std::string& relative_path, const std::string& text);
  // Progress: call begin(item) before each file, and the writer reports done/total.
  void begin(const std::string& item);
  void check_cancel() const;
  const ConvertOptions& options() const;
  // Moves the files into place, writes stats and dataset.json; throws ft::Error listing every
  // skipped file when nothing converted.
  ConvertSummary finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace ft
