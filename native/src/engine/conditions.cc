#include "freetalker/engine/conditions.h"

#include <algorithm>
#include <cmath>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/engine/wavlm.h"

namespace ft {
namespace {

std::string segment_name(const Timeline& timeline, const TimelineSegment& seg) {
  return timeline.source + ": segment " + std::to_string(seg.index);
}

}  // namespace

TalkConditions TalkConditions::build(const Timeline& timeline, const TimelinePlan& plan, InferenceModel& model,
                                     const std::atomic<bool>* cancel) {
  TalkConditions c;
  c.audio_dim_ = model.bundle.config.audio_dim;
  c.text_.resize(timeline.segments.size());
  std::map<std::string, std::string> band_notes;  // per audio file, like the features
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
      auto found = c.decoded_.find(seg.audio);
      if (found == c.decoded_.end()) {
        MatrixF feats;
        try {
          feats = speech_features_from_file(seg.audio, model.bundle.audio, model.directory(), {}, {}, cancel);
        } catch (const Cancelled&) {
          throw;
        } catch (const Error& e) {
          throw Error(segment_name(timeline, seg) + ": " + e.what());
        }
        found = c.decoded_.emplace(seg.audio, std::move(feats)).first;
        band_notes[seg.audio] = narrow_band_note(audio_file_rate(seg.audio));
      }
      const MatrixF& feats = found->second;
      const int offset = int(std::lround(seg.audio_offset * kModelFps));
      // An offset past the file's end would give silence without a word: say so before any sampling.
      if (offset >= feats.rows())
        throw Error(segment_name(timeline, seg) + ": audio_offset " + std::to_string(seg.audio_offset) + " s is at or past the end of " +
                    seg.audio + " (" + std::to_string(double(feats.rows()) / kModelFps) + " s long)");
      // Frame f plays feature row offset + (f − f0); only rows inside the file have speech.
      const int first = std::min(f1, std::max(f0, f0 - offset));
      const int last = std::max(first, std::min(f1, f0 + int(feats.rows()) - offset));
      if (last > first)
        c.spans_.push_back({first, last, speech_as_model_sees(feats.middleRows(offset + (first - f0), last - first), model.bundle.audio)});
      info["audio_frames"] = last - first;
      if (const std::string& note = band_notes[seg.audio]; !note.empty()) info["audio_warning"] = note;
      if (last - first < f1 - f0) info["audio_note"] = "the audio ends before the segment: the rest has no speech";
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

void TalkConditions::release_speech() {
  spans_.clear();
  decoded_.clear();
}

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
