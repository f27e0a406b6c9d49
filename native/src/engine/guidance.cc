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
// A guided student's rows also carry their γ: min(γ, guidance_max) on a text row (and its silent row),
// 1 on ∅ rows (what its training gave them); an item beyond guidance_max mixes its ∅ row with weight
// γ / guidance_max, i.e. x̂0 = ∅ + (γ / γ_max)·(x̂0(γ_max) − ∅), eq. 2's straight line continued.
struct GuidancePlan {
  int64_t batch = 0;
  std::vector<int64_t> mixed_items;  // items whose ∅ row follows the primary rows
  torch::Tensor mixed_index;         // the same, as an int64 tensor on the conditions' device
  torch::Tensor mixed_gamma;         // [M, 1, 1] in the conditions' dtype
  std::vector<int64_t> silent_items; // items whose silent row follows the ∅ rows
  torch::Tensor silent_index;
  double speech_scale = 1.0;
  int speech_from = 0;
  int text_from = 0;                 // 0 for a guided student: its γ is an input, not a mix
  bool mixed_all_above_one = false;  // every mixing item has γ > 1
  torch::Tensor text_rows;           // [B + M + S, text_dim]
  torch::Tensor audio_rows;          // [B + M + S, N, audio_dim]
  torch::Tensor gamma_rows;          // [B + M + S] for a guided student, else undefined
  torch::Tensor speech_columns;      // [1, 1, D]: speech_guidance_columns, when there are silent rows
  int64_t extra_rows() const { return static_cast<int64_t>(mixed_items.size() + silent_items.size()); }
};

torch::Tensor index_tensor(const std::vector<int64_t>& items, const torch::Device& device) {
  return torch::tensor(items, torch::TensorOptions().dtype(torch::kInt64)).to(device);
}

std::shared_ptr<const GuidancePlan> make_plan(const GuidedConditions& c, double guidance_max, int64_t motion_dim) {
  validate(c);
  auto plan = std::make_shared<GuidancePlan>();
  plan->batch = c.text.size(0);
  plan->speech_scale = c.speech_scale;
  plan->speech_from = c.speech_from;
  plan->text_from = guidance_max > 0 ? 0 : c.text_from;
  const std::vector<bool> speech = items_with_speech(c);
  std::vector<double> gammas, row_gammas;
  std::vector<torch::Tensor> primary_text;
  for (std::size_t i = 0; i < c.has_text.size(); ++i) {
    const auto item = static_cast<int64_t>(i);
    primary_text.push_back(needs_text_branch(c, i) ? c.text[item] : torch::zeros_like(c.text[item]));
    row_gammas.push_back(needs_text_branch(c, i) ? std::min(c.gamma[i], guidance_max) : 1.0);
    if (mixes_branches(c, i, guidance_max)) {
      plan->mixed_items.push_back(item);
      gammas.push_back(guidance_max > 0 ? c.gamma[i] / guidance_max : c.gamma[i]);
    }
    if (speech[i]) plan->silent_items.push_back(item);
  }
  if (guidance_max > 0) {
    for (std::size_t m = 0; m < plan->mixed_items.size(); ++m) row_gammas.push_back(1.0);
    for (const int64_t item : plan->silent_items) row_gammas.push_back(row_gammas[static_cast<std::size_t>(item)]);
    plan->gamma_rows = torch::tensor(row_gammas, torch::TensorOptions().dtype(torch::kFloat64)).to(c.audio.options());
  }
  plan->mixed_all_above_one = std::all_of(plan->mixed_items.begin(), plan->mixed_items.end(),
                                          [&](int64_t item) { return c.gamma[static_cast<std::size_t>(item)] > 1.0; });
  const auto mixed = static_cast<int64_t>(plan->mixed_items.size());
  const auto silent = static_cast<int64_t>(plan->silent_items.size());
  torch::Tensor text = torch::stack(primary_text);
  std::vector<torch::Tensor> text_rows{text}, audio_rows{c.audio};
  const auto device = c.text.device();
  if (mixed > 0) {
    plan->mixed_index = index_tensor(plan->mixed_items, device);
    plan->mixed_gamma = torch::tensor(gammas, torch::TensorOptions().dtype(torch::kFloat64))
                            .to(c.audio.options())
                            .view({mixed, 1, 1});
    text_rows.push_back(torch::zeros({mixed, c.text.size(1)}, c.text.options()));
    audio_rows.push_back(c.audio.index_select(0, plan->mixed_index));
  }
  if (silent > 0) {
    plan->silent_index = index_tensor(plan->silent_items, device);
    text_rows.push_back(text.index_select(0, plan->silent_index));
    audio_rows.push_back(torch::zeros({silent, c.audio.size(1), c.audio.size(2)}, c.audio.options()));
  }
  if (silent > 0) plan->speech_columns = speech_guidance_columns(motion_dim).to(c.audio.options()).view({1, 1, -1});
  plan->text_rows = torch::cat(text_rows);
  plan->audio_rows = torch::cat(audio_rows);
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

int64_t guided_forward_rows(const GuidedConditions& conditions, double guidance_max) {
  validate(conditions);
  int64_t rows = 0;
  for (std::size_t i = 0; i < conditions.has_text.size(); ++i) rows += 1 + (mixes_branches(conditions, i, guidance_max) ? 1 : 0);
  for (const bool speech : items_with_speech(conditions)) rows += speech ? 1 : 0;
  return rows;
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
    if (plan->extra_rows() == 0) return net->forward(x_t, t, plan->text_rows, plan->audio_rows, plan->gamma_rows);

    // Outside a guidance interval its extra rows are left out of the forward: the silent rows below
    // speech_from, the ∅ rows below text_from when every item that mixes has γ > 1 (capped at 1 there,
    // such an item needs only its text branch).
    const int64_t now = t.max().item<int64_t>();
    const bool text_now = now >= plan->text_from;
    const bool speech_now = !plan->silent_items.empty() && now >= plan->speech_from;
    const bool mixed_now = !plan->mixed_items.empty() && (text_now || !plan->mixed_all_above_one);
    const auto mixed = static_cast<int64_t>(plan->mixed_items.size()), silent = static_cast<int64_t>(plan->silent_items.size());
    std::vector<torch::Tensor> x_rows{x_t}, t_rows{t}, text_rows{plan->text_rows.narrow(0, 0, plan->batch)},
        audio_rows{plan->audio_rows.narrow(0, 0, plan->batch)}, gamma_rows;
    if (plan->gamma_rows.defined()) gamma_rows.push_back(plan->gamma_rows.narrow(0, 0, plan->batch));
    const auto add_rows = [&](const torch::Tensor& index, int64_t first, int64_t count) {
      x_rows.push_back(x_t.index_select(0, index.to(x_t.device())));
      t_rows.push_back(t.index_select(0, index.to(t.device())));
      text_rows.push_back(plan->text_rows.narrow(0, first, count));
      audio_rows.push_back(plan->audio_rows.narrow(0, first, count));
      if (plan->gamma_rows.defined()) gamma_rows.push_back(plan->gamma_rows.narrow(0, first, count));
    };
    if (mixed_now) add_rows(plan->mixed_index, plan->batch, mixed);
    if (speech_now) add_rows(plan->silent_index, plan->batch + mixed, silent);
    if (x_rows.size() == 1)  // nothing extra now: the primary rows alone
      return net->forward(x_t, t, text_rows[0], audio_rows[0], gamma_rows.empty() ? torch::Tensor() : gamma_rows[0]);
    const torch::Tensor out = net->forward(torch::cat(x_rows), torch::cat(t_rows), torch::cat(text_rows), torch::cat(audio_rows),
                                           gamma_rows.empty() ? torch::Tensor() : torch::cat(gamma_rows));

    const torch::Tensor primary = out.narrow(0, 0, plan->batch);
    torch::Tensor x0 = primary.clone();
    if (mixed_now) {
      const torch::Tensor index = plan->mixed_index.to(out.device());
      const torch::Tensor with_text = primary.index_select(0, index);
      const torch::Tensor without_text = out.narrow(0, plan->batch, mixed);
      torch::Tensor gamma = plan->mixed_gamma.to(out.options());
      if (!text_now) gamma = gamma.clamp_max(1.0);
      x0.index_copy_(0, index, gamma * with_text + (1.0 - gamma) * without_text);
    }
    if (speech_now) {
      const torch::Tensor index = plan->silent_index.to(out.device());
      const torch::Tensor on_silence = out.narrow(0, plan->batch + (mixed_now ? mixed : 0), index.size(0));
      const torch::Tensor speech_part = (primary.index_select(0, index) - on_silence) * plan->speech_columns.to(out.device());
      x0.index_add_(0, index, (plan->speech_scale - 1.0) * speech_part);
    }
    return x0;
  };
}

}  // namespace ft
