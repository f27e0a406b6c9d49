// Text guidance, paper eq. (2): x̂0 = γ·D(x, t, [d, a]) + (1 − γ)·D(x, t, [∅, a]), with ∅ = zero text
// (the official model is trained with zero text for text-less items; DESIGN notes §0.2, §5.4).
// Both branches share ONE batched forward: a forward per branch would double the per-step overhead.
#include "freetalker/engine/guidance.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace {

bool needs_text_branch(const GuidedConditions& c, std::size_t i) {
  return c.has_text[i] && c.gamma[i] != 0.0;
}
// guidance_max > 0 (a guided student): γ is the network's input up to guidance_max, so an item needs
// its ∅ branch only beyond it, where the prediction extrapolates from ∅ through the one at guidance_max.
bool needs_null_branch(const GuidedConditions& c, std::size_t i, double guidance_max) {
  if (guidance_max > 0) return !c.has_text[i] || c.gamma[i] > guidance_max;
  return !c.has_text[i] || c.gamma[i] != 1.0;
}
bool mixes_branches(const GuidedConditions& c, std::size_t i, double guidance_max) {
  return needs_text_branch(c, i) && needs_null_branch(c, i, guidance_max);
}
// Speech guidance needs the item's primary branch on silence; an item without speech has no difference.
std::vector<bool> items_with_speech(const GuidedConditions& c) {
  std::vector<bool> speech(c.has_text.size(), false);
  if (c.speech_scale == 1.0) return speech;
  const torch::Tensor any = c.audio.abs().flatten(1).amax(1).gt(0).to(torch::kCPU);
  for (std::size_t i = 0; i < speech.size(); ++i) speech[i] = any[static_cast<int64_t>(i)].item<bool>();
  return speech;
}

void validate(const GuidedConditions& c) {
  if (!c.text.defined() || c.text.dim() != 2) throw Error("guidance: text must be [B, text_dim]");
  if (!c.audio.defined() || c.audio.dim() != 3) throw Error("guidance: audio must be [B, N, audio_dim]");
  const auto batch = c.text.size(0);
  if (c.audio.size(0) != batch) {
    throw Error("guidance: audio batch " + std::to_string(c.audio.size(0)) + " differs from text batch " +
                std::to_string(batch));
  }
  if (static_cast<int64_t>(c.has_text.size()) != batch || static_cast<int64_t>(c.gamma.size()) != batch) {
    throw Error("guidance: has_text (" + std::to_string(c.has_text.size()) + ") and gamma (" +
                std::to_string(c.gamma.size()) + ") need one entry per item (" + std::to_string(batch) + ")");
  }
  for (std::size_t i = 0; i < c.gamma.size(); ++i) {
    if (!std::isfinite(c.gamma[i]))
      throw Error("guidance: gamma of item " + std::to_string(i) + " is not finite");
  }
  if (!std::isfinite(c.speech_scale)) throw Error("guidance: speech_scale is not finite");
}

// Row layout of the batched forward, fixed for the whole chain: rows 0..B−1 are the items' primary
// branch (text when γ ≠ 0, else ∅), followed by one ∅ row per item that mixes both branches, then one
// silent row (primary text, zero speech) per item under speech guidance. When no item mixes and s = 1,
// the forward is exactly net(x_t, t, text-or-∅, audio), so γ ∈ {0, 1} are bit-exact.
// Below text_from an item with γ > 1 is capped at 1, its text branch alone, so only the items with
// γ < 1 keep their ∅ rows there (the `mixed_below` rows, a subset of `mixed`).
// A guided student's rows also carry their γ: min(γ, guidance_max) on a text row (and its silent row),
// 1 on ∅ rows (what its training gave them); an item beyond guidance_max mixes its ∅ row with weight
// γ / guidance_max, i.e. x̂0 = ∅ + (γ / γ_max)·(x̂0(γ_max) − ∅), eq. 2's straight line continued.
struct ExtraRows {
  std::vector<int64_t> items;  // the batch items these rows belong to, in row order
  torch::Tensor index;         // the same, as an int64 tensor on the conditions' device
  torch::Tensor gamma;         // [M, 1, 1] in the conditions' dtype: the mixing weight (∅ rows only)
  torch::Tensor text, audio;   // [M, text_dim], [M, N, audio_dim]
  torch::Tensor gamma_rows;    // [M] for a guided student, else undefined
  int64_t size() const { return static_cast<int64_t>(items.size()); }
};

struct GuidancePlan {
  int64_t batch = 0;
  torch::Tensor text_rows, audio_rows, gamma_rows;  // the primary rows: [B, text_dim], [B, N, audio_dim], [B]
  ExtraRows mixed;        // every item that mixes both branches
  ExtraRows mixed_below;  // the mixing items with γ < 1, the only ones that mix below text_from
  ExtraRows silent;       // every item under speech guidance
  double speech_scale = 1.0;
  int speech_from = 0;
  int text_from = 0;             // 0 for a guided student: its γ is an input, not a mix
  torch::Tensor speech_columns;  // [1, 1, D]: speech_guidance_columns, when there are silent rows
  bool has_extra_rows() const { return mixed.size() + silent.size() > 0; }
  struct ActiveRows {
    const ExtraRows* mixed;  // the ∅ rows run now
    bool speech;             // whether the silent rows run now
  };
  // Outside a guidance interval its extra rows are left out of the forward: the silent rows below
  // speech_from, the ∅ rows of the items with γ > 1 below text_from (capped at 1 there, such an item
  // needs only its text branch).
  ActiveRows active_at(int64_t timestep) const {
    return {timestep >= text_from ? &mixed : &mixed_below, silent.size() > 0 && timestep >= speech_from};
  }
};
using ActiveRows = GuidancePlan::ActiveRows;

torch::Tensor index_tensor(const std::vector<int64_t>& items, const torch::Device& device) {
  return torch::tensor(items, torch::TensorOptions().dtype(torch::kInt64)).to(device);
}

// Extra rows for `items`: their own x_t rows with `text` and `audio` (already one row per item).
ExtraRows extra_rows(std::vector<int64_t> items, const std::vector<double>& mix_gammas, const std::vector<double>& row_gammas,
                     torch::Tensor text, torch::Tensor audio, const GuidedConditions& c) {
  ExtraRows rows;
  rows.items = std::move(items);
  if (rows.items.empty()) return rows;
  rows.index = index_tensor(rows.items, c.text.device());
  const auto m = rows.size();
  if (!mix_gammas.empty())
    rows.gamma = torch::tensor(mix_gammas, torch::TensorOptions().dtype(torch::kFloat64)).to(c.audio.options()).view({m, 1, 1});
  if (!row_gammas.empty()) rows.gamma_rows = torch::tensor(row_gammas, torch::TensorOptions().dtype(torch::kFloat64)).to(c.audio.options());
  rows.text = std::move(text);
  rows.audio = std::move(audio);
  return rows;
}

// The ∅ rows of the mixing items `items`, weighted `gammas`.
ExtraRows null_rows(const std::vector<int64_t>& items, const std::vector<double>& gammas, const GuidedConditions& c,
                    bool student) {
  const auto m = static_cast<int64_t>(items.size());
  const torch::Tensor audio = m > 0 ? c.audio.index_select(0, index_tensor(items, c.text.device())) : torch::Tensor();
  return extra_rows(items, gammas, student ? std::vector<double>(items.size(), 1.0) : std::vector<double>{},
                    torch::zeros({m, c.text.size(1)}, c.text.options()), audio, c);
}

std::shared_ptr<const GuidancePlan> make_plan(const GuidedConditions& c, double guidance_max, int64_t motion_dim) {
  validate(c);
  auto plan = std::make_shared<GuidancePlan>();
  plan->batch = c.text.size(0);
  plan->speech_scale = c.speech_scale;
  plan->speech_from = c.speech_from;
  const bool student = guidance_max > 0;
  plan->text_from = student ? 0 : c.text_from;
  const std::vector<bool> speech = items_with_speech(c);
  std::vector<int64_t> mixed, mixed_below, silent;
  std::vector<double> mixed_gammas, below_gammas, row_gammas;
  std::vector<torch::Tensor> primary_text;
  for (std::size_t i = 0; i < c.has_text.size(); ++i) {
    const auto item = static_cast<int64_t>(i);
    primary_text.push_back(needs_text_branch(c, i) ? c.text[item] : torch::zeros_like(c.text[item]));
    row_gammas.push_back(needs_text_branch(c, i) ? std::min(c.gamma[i], guidance_max) : 1.0);
    if (mixes_branches(c, i, guidance_max)) {
      const double weight = student ? c.gamma[i] / guidance_max : c.gamma[i];
      mixed.push_back(item);
      mixed_gammas.push_back(weight);
      if (c.gamma[i] < 1.0) {
        mixed_below.push_back(item);
        below_gammas.push_back(weight);
      }
    }
    if (speech[i]) silent.push_back(item);
  }
  plan->text_rows = torch::stack(primary_text);
  plan->audio_rows = c.audio;
  if (student) plan->gamma_rows = torch::tensor(row_gammas, torch::TensorOptions().dtype(torch::kFloat64)).to(c.audio.options());
  plan->mixed = null_rows(mixed, mixed_gammas, c, student);
  plan->mixed_below = null_rows(mixed_below, below_gammas, c, student);
  if (!silent.empty()) {
    const torch::Tensor index = index_tensor(silent, c.text.device());
    std::vector<double> silent_gammas;
    if (student)
      for (const int64_t item : silent) silent_gammas.push_back(row_gammas[static_cast<std::size_t>(item)]);
    plan->silent = extra_rows(silent, {}, silent_gammas, plan->text_rows.index_select(0, index),
                              torch::zeros({index.size(0), c.audio.size(1), c.audio.size(2)}, c.audio.options()), c);
    plan->speech_columns = speech_guidance_columns(motion_dim).to(c.audio.options()).view({1, 1, -1});
  }
  return plan;
}

}  // namespace

torch::Tensor speech_guidance_columns(int64_t motion_dim) {
  if (motion_dim != FeatureLayout::kDim) return torch::ones({motion_dim});
  std::vector<float> columns(static_cast<std::size_t>(motion_dim), 1.0f);
  for (const int joint : kSpeechGuidanceFreeJoints)
    for (const int column : joint_feature_columns(joint)) columns[static_cast<std::size_t>(column)] = 0.0f;
  std::fill(columns.begin() + FeatureLayout::kContacts, columns.end(), 0.0f);   // the contacts close the layout
  return torch::tensor(columns);
}

torch::Tensor speech_smoothing_weight(const torch::Tensor& audio) {
  if (audio.dim() != 3) throw Error("speech smoothing: audio must be [B, N, audio_dim]");
  const torch::Tensor speech = (audio.abs().amax(-1, /*keepdim=*/true) > 0).to(torch::kFloat);
  // Twice the blurred indicator, capped: 1 on every frame with speech (the blur is ½ at its edge), then
  // falling smoothly to 0 outside.
  return (2.0 * smooth_over_time(speech, kSpeechSmoothingFeatherFrames)).clamp_max(1.0).to(audio.options());
}

int64_t guided_forward_rows(const GuidedConditions& conditions, double guidance_max, int timestep) {
  const std::shared_ptr<const GuidancePlan> plan = make_plan(conditions, guidance_max, /*motion_dim=*/1);
  const ActiveRows active = plan->active_at(timestep);
  return plan->batch + active.mixed->size() + (active.speech ? plan->silent.size() : 0);
}

X0Predictor guided_predictor(Denoiser net, GuidedConditions conditions) {
  if (net.is_empty()) throw Error("guidance: no denoiser");
  std::shared_ptr<const GuidancePlan> plan = make_plan(conditions, net->config().guidance_max, net->config().motion_dim);
  const int64_t frames = conditions.audio.size(1);
  return [net, plan, frames](const torch::Tensor& x_t, const torch::Tensor& t) mutable {
    if (x_t.dim() != 3 || x_t.size(0) != plan->batch || x_t.size(1) != frames) {
      throw Error("guidance: x_t must be [" + std::to_string(plan->batch) + ", " + std::to_string(frames) +
                  ", D] to match the conditions");
    }
    if (t.dim() != 1 || t.size(0) != plan->batch) throw Error("guidance: t must be [B]");
    torch::NoGradGuard no_grad;
    if (!plan->has_extra_rows()) return net->forward(x_t, t, plan->text_rows, plan->audio_rows, plan->gamma_rows);

    const ActiveRows active = plan->active_at(t.max().item<int64_t>());
    const ExtraRows& mixed = *active.mixed;
    const bool speech_now = active.speech;
    std::vector<torch::Tensor> x_rows{x_t}, t_rows{t}, text_rows{plan->text_rows}, audio_rows{plan->audio_rows}, gamma_rows;
    if (plan->gamma_rows.defined()) gamma_rows.push_back(plan->gamma_rows);
    const auto add_rows = [&](const ExtraRows& rows) {
      x_rows.push_back(x_t.index_select(0, rows.index.to(x_t.device())));
      t_rows.push_back(t.index_select(0, rows.index.to(t.device())));
      text_rows.push_back(rows.text);
      audio_rows.push_back(rows.audio);
      if (rows.gamma_rows.defined()) gamma_rows.push_back(rows.gamma_rows);
    };
    if (mixed.size() > 0) add_rows(mixed);
    if (speech_now) add_rows(plan->silent);
    if (x_rows.size() == 1)  // nothing extra now: the primary rows alone
      return net->forward(x_t, t, plan->text_rows, plan->audio_rows, plan->gamma_rows);
    const torch::Tensor out = net->forward(torch::cat(x_rows), torch::cat(t_rows), torch::cat(text_rows), torch::cat(audio_rows),
                                           gamma_rows.empty() ? torch::Tensor() : torch::cat(gamma_rows));

    const torch::Tensor primary = out.narrow(0, 0, plan->batch);
    torch::Tensor x0 = primary.clone();
    if (mixed.size() > 0) {
      const torch::Tensor index = mixed.index.to(out.device());
      const torch::Tensor with_text = primary.index_select(0, index);
      const torch::Tensor without_text = out.narrow(0, plan->batch, mixed.size());
      const torch::Tensor gamma = mixed.gamma.to(out.options());
      x0.index_copy_(0, index, gamma * with_text + (1.0 - gamma) * without_text);
    }
    if (speech_now) {
      const torch::Tensor index = plan->silent.index.to(out.device());
      const torch::Tensor on_silence = out.narrow(0, plan->batch + mixed.size(), plan->silent.size());
      const torch::Tensor speech_part = (primary.index_select(0, index) - on_silence) * plan->speech_columns.to(out.device());
      x0.index_add_(0, index, (plan->speech_scale - 1.0) * speech_part);
    }
    return x0;
  };
}

}  // namespace ft
