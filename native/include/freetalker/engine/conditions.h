// The conditions stage (DESIGN §6, §9): what each model frame of a planned talk is conditioned on, and
// the per-clip conditions DoubleTake samples; also the batched conditions of free-standing clips
// (evaluation requests). Shared by generate() and eval_subjects.h, so both read speech and text alike.
//
//   ft::TalkConditions talk = ft::TalkConditions::build(timeline, plan, model, cancel);
//   torch::Tensor rows = talk.speech_rows(from, count);   // [count, audio_dim]; zeros where nobody speaks
//   std::vector<ft::TakeClip> clips = talk.take_clips(timeline, plan, seed);
//   talk.segment_report;     // per segment: frames, γ, text, audio, audio frames, unknown words
//
// Speech: model frame f of a segment plays feature row audio_offset·20 + (f − segment start), and only
// rows inside the file have speech; only those rows are decoded and computed (with 1 s of context on
// each side, so they equal the whole file's), and each file's header is read once. Text: one embedding
// per segment with text. Seeds: a clip's is the segment's seed (else the talk's) mixed with its index.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "freetalker/base/types.h"
#include "freetalker/engine/double_take.h"
#include "freetalker/engine/inference_model.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"

namespace ft {

class TalkConditions {
 public:
  // Throws ft::Error naming the timeline and segment (unreadable audio, a model without speech input).
  static TalkConditions build(const Timeline& timeline, const TimelinePlan& plan, InferenceModel& model,
                              const std::atomic<bool>* cancel = nullptr);

  torch::Tensor speech_rows(int from, int count) const;
  std::vector<TakeClip> take_clips(const Timeline& timeline, const TimelinePlan& plan, std::uint64_t seed) const;
  void release_speech();   // frees the speech rows once sampling is done

  nlohmann::json segment_report = nlohmann::json::array();

 private:
  struct SpeechSpan {
    int first_frame, end_frame;   // model frames [first_frame, end_frame) play the rows in order
    MatrixF rows;                 // the span's features as the model sees them (speech_as_model_sees)
  };
  int audio_dim_ = 0;
  std::vector<SpeechSpan> spans_;
  std::vector<torch::Tensor> text_;          // per segment: [text_dim] on the CPU, undefined without text
};

// One free-standing clip's conditions: a prompt ("" = ∅), its γ, and speech rows (empty = none).
struct ClipCondition {
  std::string text;
  double gamma = 1.0;
  const MatrixF* speech = nullptr;   // frames × audio_dim when set
};

// The guided predictor's conditions for a batch of clips sampled in windows of `frames` rows.
GuidedConditions batch_conditions(InferenceModel& model, const std::vector<ClipCondition>& clips, int frames);

}  // namespace ft
