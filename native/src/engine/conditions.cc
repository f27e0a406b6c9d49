#include "freetalker/engine/conditions.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/engine/wavlm.h"
#include "freetalker/timeline/segment_label.h"

namespace ft {
namespace {

// Audio decoded beyond each end of the rows a segment plays: every feature column depends only on the
// audio within ~0.1 s of its frame (audio_features.h), so with 1 s of context the rows equal the whole
// file's. A minute of a one-hour recording then costs a minute of decoding and features, not an hour.
constexpr int kSpeechContextRows = 20;

// The slice must also start on a sample where every analysis grid of the whole file has a step (the
// onset detector's 256-sample hop is no divisor of the 800-sample row): else its onsets land a hop apart.
int aligned_first_row(int row, const AudioFeatureConfig& config) {
  const int grid = std::lcm(std::lcm(config.hop, config.onset_hop), config.prosody_hop) / config.hop;
  return row - row % grid;
}

std::string segment_name(const Timeline& timeline, const TimelineSegment& seg) {
  return timeline.source + ": " + segment_label(seg.index);
}

// One audio file as the segments using it see it: its header, and its length in feature rows.
struct SpeechFile {
  AudioFileHeader header;
  int rows = 0;        // feature rows of the whole file
  MatrixF whole;       // only for a stream that does not state its length: the whole file's features
};

SpeechFile open_speech_file(const std::string& path, const InferenceModel& model, const std::atomic<bool>* cancel) {
  const AudioFeatureConfig& config = model.bundle.audio;
  SpeechFile file;
  file.header = read_audio_header(path);
  if (file.header.frames >= 0 && file.header.sample_rate > 0) {
    const auto samples = std::llround(double(file.header.frames) * config.sample_rate / file.header.sample_rate);
    file.rows = audio_frame_count(size_t(samples), config.hop);
  } else {
    file.whole = speech_features_from_file(path, config, model.directory(), {}, {}, cancel);
    file.rows = int(file.whole.rows());
  }
  return file;
}

// Feature rows [from, to) of the file, computed from that span of its audio and its context only.
MatrixF speech_file_rows(const std::string& path, const SpeechFile& file, const InferenceModel& model, int from, int to,
                         const std::atomic<bool>* cancel) {
  if (file.whole.size()) return file.whole.middleRows(from, to - from);
  const AudioFeatureConfig& config = model.bundle.audio;
  const int first = aligned_first_row(std::max(0, from - kSpeechContextRows), config);
  const int end = std::min(file.rows, to + kSpeechContextRows);
  const double row_seconds = double(config.hop) / config.sample_rate;
  AudioDecodeOptions span;
  span.start_seconds = first * row_seconds;
  span.length_seconds = (end - first) * row_seconds;
  const MatrixF features = speech_features_from_file(path, config, model.directory(), span, {}, cancel);
  MatrixF rows = MatrixF::Zero(to - from, features.cols());  // a row short at the file's end stays silent
  const int available = std::clamp(int(features.rows()) - (from - first), 0, to - from);
  rows.topRows(available) = features.middleRows(from - first, available);
  return rows;
}

}  // namespace

TalkConditions TalkConditions::build(const Timeline& timeline, const TimelinePlan& plan, InferenceModel& model,
                                     const std::atomic<bool>* cancel) {
  TalkConditions c;
  c.audio_dim_ = model.bundle.config.audio_dim;
  c.text_.resize(timeline.segments.size());
  std::map<std::string, SpeechFile> files;  // each file's header read once, however many segments use it
  for (size_t s = 0; s < timeline.segments.size(); ++s) {
    if (cancel && cancel->load()) throw Cancelled();
    const TimelineSegment& seg = timeline.segments[s];
    const int f0 = int(std::lround(seg.start * kModelFps));
    const int f1 = std::min(plan.total_frames, int(std::lround(seg.end * kModelFps)));
    nlohmann::json info = {{"index", seg.index}, {"start", seg.start}, {"end", seg.end}, {"frames", f1 - f0},
                           {"gamma", seg.gamma}, {"text", seg.text}, {"audio", seg.audio}};
    if (seg.has_audio()) {
      if (c.audio_dim_ != kAudioFeatureDim)
        throw Error(segment_name(timeline, seg) + " has audio but the model takes " + std::to_string(c.audio_dim_) +
                    " audio features, not " + std::to_string(kAudioFeatureDim));
      try {
        auto found = files.find(seg.audio);
        if (found == files.end()) found = files.emplace(seg.audio, open_speech_file(seg.audio, model, cancel)).first;
        const SpeechFile& file = found->second;
        const int offset = int(std::lround(seg.audio_offset * kModelFps));
        // An offset past the file's end would give silence without a word: say so before any sampling.
        if (offset >= file.rows)
          throw Error("audio_offset " + seconds_label(seg.audio_offset) + " s is at or past the end of " + seg.audio +
                      " (" + seconds_label(double(file.rows) / kModelFps) + " s long)");
        // Frame f plays feature row offset + (f − f0); only rows inside the file have speech.
        const int first = std::min(f1, std::max(f0, f0 - offset));
        const int last = std::max(first, std::min(f1, f0 + file.rows - offset));
        if (last > first) {
          const MatrixF rows = speech_file_rows(seg.audio, file, model, offset + (first - f0), offset + (last - f0), cancel);
          c.spans_.push_back({first, last, speech_as_model_sees(rows, model.bundle.audio)});
        }
        info["audio_frames"] = last - first;
        if (const std::string note = narrow_band_note(file.header.sample_rate); !note.empty()) info["audio_warning"] = note;
        if (last - first < f1 - f0) info["audio_note"] = "the audio ends before the segment: the rest has no speech";
      } catch (const Cancelled&) {
        throw;
      } catch (const Error& e) {
        throw Error(segment_name(timeline, seg) + ": " + e.what());
      }
    }
    if (seg.has_text()) {
      const TextPromptInfo prompt = model.text.inspect(seg.text);
      info["unknown_words"] = prompt.unknown_words;
      info["truncated"] = prompt.truncated;
      c.text_[s] = encode_prompts(model, {seg.text})[0];
    }
    c.segment_report.push_back(info);
  }
  return c;
}

torch::Tensor TalkConditions::speech_rows(int from, int count) const {
  torch::Tensor rows = torch::zeros({count, audio_dim_});
  for (const SpeechSpan& span : spans_) {
    const int a = std::max(from, span.first_frame), z = std::min(from + count, span.end_frame);
    if (z <= a) continue;
    const float* src = span.rows.row(a - span.first_frame).data();
    std::copy(src, src + std::size_t(z - a) * std::size_t(audio_dim_), rows[a - from].data_ptr<float>());
  }
  return rows;
}

std::vector<TakeClip> TalkConditions::take_clips(const Timeline& timeline, const TimelinePlan& plan,
                                                 std::uint64_t seed) const {
  std::vector<TakeClip> clips;
  for (size_t i = 0; i < plan.clips.size(); ++i) {
    const PlannedClip& p = plan.clips[i];
    const TimelineSegment* seg = p.segment >= 0 ? &timeline.segments[size_t(p.segment)] : nullptr;   // null in gaps
    TakeClip c;
    c.start = p.start;
    c.length = p.length;
    c.seed = mix_seed(seg && seg->seed ? *seg->seed : seed, i);
    if (seg && seg->has_text() && text_[size_t(p.segment)].defined()) {
      c.text = text_[size_t(p.segment)];
      c.has_text = true;
      c.gamma = seg->gamma;
    }
    clips.push_back(c);
  }
  return clips;
}

void TalkConditions::release_speech() { spans_.clear(); }

GuidedConditions batch_conditions(InferenceModel& model, const std::vector<ClipCondition>& clips, int frames) {
  const int audio_dim = model.bundle.config.audio_dim;
  GuidedConditions cond;
  std::vector<std::string> prompts;
  cond.audio = torch::zeros({int64_t(clips.size()), frames, audio_dim});
  for (size_t k = 0; k < clips.size(); ++k) {
    const ClipCondition& c = clips[k];
    prompts.push_back(c.text);
    cond.has_text.push_back(!c.text.empty());
    cond.gamma.push_back(c.gamma);
    if (c.speech && c.speech->size() > 0) {
      if (c.speech->cols() != audio_dim || c.speech->rows() > frames)
        throw Error("conditions: clip " + std::to_string(k) + " has speech of shape " + std::to_string(c.speech->rows()) +
                    " × " + std::to_string(c.speech->cols()) + "; the model takes at most " + std::to_string(frames) +
                    " × " + std::to_string(audio_dim));
      const MatrixF seen = speech_as_model_sees(*c.speech, model.bundle.audio);
      std::copy(seen.data(), seen.data() + seen.size(), cond.audio[int64_t(k)].data_ptr<float>());
    }
  }
  cond.text = encode_prompts(model, prompts).to(model.device);
  cond.audio = cond.audio.to(model.device);
  return cond;
}

}  // namespace ft
