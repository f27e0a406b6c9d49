// Converters → the training-dataset format (training_dataset.h, SPEC §10): one clip per recording,
// 659 features at 20 fps, optional 1133 audio features, captions, source tag, 8:1:1 split by recording.
//
//   ft::ConvertOptions opt;
//   opt.output = "data/beat2-20fps";
//   opt.progress = [](const ft::ConvertProgress& p) { std::fprintf(stderr, "%d/%d %s\n", p.done, p.total, p.item.c_str()); };
//   ft::ConvertSummary s = ft::convert_beat2("BEAT2/beat_english_v2.0.0", opt);   // smplxflame_30/ + wave16k/
//   std::puts(s.text().c_str());        // clips, minutes per split, skipped files with their reasons
//
//   ft::BvhConvertOptions bvh;                                  // bone map "auto", units "auto"
//   ft::convert_bvh({"01_01.bvh", "131_01.bvh"}, bvh, opt);     // retargeted to SMPL-X (bvh_retarget.h)
//   ft::AmassConvertOptions amass{"index.csv", "texts"};
//   ft::convert_amass("AMASS", amass, opt);                     // HumanML3D ranges + captions
//   ft::convert_joints({"new_joints/012314.npy"}, {}, opt);     // SMPL-X fitted to positions (joints_fit.h)
//
// All converters write through ft::DatasetWriter below, so every dataset has the same split rule,
// statistics, staging and summary.
//
// Rows: encode_features gives T−1 rows for T frames at 20 fps; row k describes frame k (time k/20 s),
// which is also the time of audio feature row k (audio_features.h), the pairing `freetalker generate`
// uses at inference. A clip therefore keeps min(T−1, audio rows) rows of both (no shift, unlike the
// official h5 builder's audio[1:], official-code-notes §3.2).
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
#include "freetalker/data/bvh_retarget.h"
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
  double seconds = 0;                          // wall time
  std::string text() const;                    // the multi-line summary the CLI prints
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
  // Writes the clip (motion required; audio trimmed with motion to the shorter of the two).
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

// BEAT2: DIR/smplxflame_30/*.npz + DIR/wave16k/*.wav [+ DIR/textgrid/*.TextGrid], or all in DIR
// (flat). Motion is read with read_smplx_npz, brought Y-up (detected), resampled to 20 fps by slerp.
// Each recording's TextGrid "words" tier is written as DIR/transcripts/<id>.txt (not a caption: the
// paper trains BEAT with the null text). Source tag "beat2".
ConvertSummary convert_beat2(const std::string& dir, const ConvertOptions& options);

// The words of a Praat TextGrid's "words" tier in time order (empty intervals dropped).
std::vector<std::string> read_textgrid_words(const std::string& path);

struct BvhConvertOptions {
  std::string bone_map = "auto";      // auto (best built-in), a built-in name (beat, cmu, mixamo, smplx) or a map file
  RetargetConfig retarget;
  // Captions per file: a CSV whose header names a file column ("file") and a text column
  // ("description" or "caption"), e.g. ../shared/data/cmu/descriptions.csv. Empty = none.
  std::string captions_csv;
  std::string audio_dir;              // where <stem>.wav is looked for besides the BVH's own folder
};

// Each BVH → one clip (id = file stem). Audio: <stem>.wav next to the file or in audio_dir. Source "bvh".
ConvertSummary convert_bvh(const std::vector<std::string>& files, const BvhConvertOptions& bvh, const ConvertOptions& options);

struct AmassConvertOptions {
  // HumanML3D's index.csv (source_path, start_frame, end_frame, new_name). Empty = every *.npz under
  // DIR becomes one whole clip without captions.
  std::string index_csv;
  std::string texts_dir;              // HumanML3D texts/: <new_name>.txt lines "caption#tokens#from#to"
  // HumanML3D's head trims before its ranges apply (raw_pose_processing: Eyes_Japan_Dataset and
  // MPI_HDM05 −3 s, TotalCapture and MPI_Limits −1 s, Transitions_mocap −0.5 s). The official
  // FreeTalker pipeline forgets them, so its text and motion spans of those sets disagree.
  bool humanml3d_trims = true;
};

// AMASS SMPL-X npz (Z-up, any fps; up axis detected) → 20 fps clips. With an index, each row whose
// AMASS file exists under DIR gives a clip (id = new_name) cut to [start, end) at 20 fps after the
// trims; captions whose from/to tags are set give their own sub-clip "<new_name>_<k>". An index row's
// ./pose_data/<set>/<path>_poses.npy is looked for as <set>/<path>_stageii.npz (AMASS SMPL-X),
// <path>_poses.npz, the SMPL-X release's set names (BMLrub, HDM05, MoSh, SSM, Transitions,
// PosePrior, DFaust) and spaces as '_'. humanact12 rows are skipped (not AMASS). SMPL+H files
// (poses T×156) are read with their hands moved to SMPL-X's hand joints. Splits are by AMASS file.
// Source tag "amass".
ConvertSummary convert_amass(const std::string& dir, const AmassConvertOptions& amass, const ConvertOptions& options);

// A CSV file as rows of header → value (quoted fields and doubled quotes; no newlines inside fields).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path);

}  // namespace ft
