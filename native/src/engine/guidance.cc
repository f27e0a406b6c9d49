// Text guidance, paper eq. (2): x̂0 = γ·D(x, t, [d, a]) + (1 − γ)·D(x, t, [∅, a]), with ∅ = zero text
// (the official model is trained with zero text for text-less items; DESIGN notes §0.2, §5.4).
// Both branches share ONE batched forward: a forward per branch would double the per-step overhead.
#include "freetalker/engine/guidance.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/sampler.h"

namespace ft {
namespace {

bool needs_text_branch(const GuidedConditions& c, std::size_t i) {
  return c.has_text[i] && c.gamma[i] != 0.0;
}
bool needs_null_branch(const GuidedConditions& c, std::size_t i) {
  return !c.has_text[i] || c.gamma[i] != 1.0;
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
}

// Row layout of the batched forward, fixed for the whole chain: rows 0..B−1 are the items' primary
// branch (text when γ ≠ 0, else ∅), followed by one ∅ row per item that mixes both branches. When no
// item mixes, the forward is exactly net(x_t, t, text-or-∅, audio), so γ ∈ {0, 1} are bit-exact.
struct GuidancePlan {
  int64_t batch = 0;
  std::vector<int64_t> mixed_items;  // items whose ∅ row follows the primary rows
  torch::Tensor mixed_index;         // the same, as an int64 tensor on the conditions' device
  torch::Tensor mixed_gamma;         // [M, 1, 1] in the conditions' dtype
  torch::Tensor text_rows;           // [B + M, text_dim]
  torch::Tensor audio_rows;          // [B + M, N, audio_dim]
};

std::shared_ptr<const GuidancePlan> make_plan(const GuidedConditions& c) {
  validate(c);
  auto plan = std::make_shared<GuidancePlan>();
  plan->batch = c.text.size(0);
  std::vector<double> gammas;
  std::vector<torch::Tensor> primary_text;
  for (std::size_t i = 0; i < c.has_text.size(); ++i) {
    const auto item = static_cast<int64_t>(i);
    primary_text.push_back(needs_text_branch(c, i) ? c.text[item] : torch::zeros_like(c.text[item]));
    if (needs_text_branch(c, i) && needs_null_branch(c, i)) {
      plan->mixed_items.push_back(item);
      gammas.push_back(c.gamma[i]);
    }
  }
  const auto mixed = static_cast<int64_t>(plan->mixed_items.size());
  torch::Tensor text = torch::stack(primary_text);
  if (mixed == 0) {
    plan->text_rows = text;
    plan->audio_rows = c.audio;
    return plan;
  }
  const auto device = c.text.device();
  plan->mixed_index =
      torch::tensor(plan->mixed_items, torch::TensorOptions().dtype(torch::kInt64)).to(device);
  plan->mixed_gamma = torch::tensor(gammas, torch::TensorOptions().dtype(torch::kFloat64))
                          .to(c.audio.options())
                          .view({mixed, 1, 1});
  plan->text_rows = torch::cat({text, torch::zeros({mixed, c.text.size(1)}, c.text.options())});
  plan->audio_rows = torch::cat({c.audio, c.audio.index_select(0, plan->mixed_index)});
  return plan;
}

}  // namespace

int64_t guided_forward_rows(const GuidedConditions& conditions) {
  validate(conditions);
  int64_t rows = 0;
  for (std::size_t i = 0; i < conditions.has_text.size(); ++i) {
    rows += 1 + (needs_text_branch(conditions, i) && needs_null_branch(conditions, i) ? 1 : 0);
  }
  return rows;
}

X0Predictor guided_predictor(Denoiser net, GuidedConditions conditions) {
  if (net.is_empty()) throw Error("guidance: no denoiser");
  std::shared_ptr<const GuidancePlan> plan = make_plan(conditions);
  const int64_t frames = conditions.audio.size(1);
  return [net, plan, frames](const torch::Tensor& x_t, const torch::Tensor& t) mutable {
    if (x_t.dim() != 3 || x_t.size(0) != plan->batch || x_t.size(1) != frames) {
      throw Error("guidance: x_t must be [" + std::to_string(plan->batch) + ", " + std::to_string(frames) +
                  ", D] to match the conditions");
    }
    if (t.dim() != 1 || t.size(0) != plan->batch) throw Error("guidance: t must be [B]");
    torch::NoGradGuard no_grad;
    if (plan->mixed_items.empty()) return net->forward(x_t, t, plan->text_rows, plan->audio_rows);

    const torch::Tensor index = plan->mixed_index.to(x_t.device());
    const torch::Tensor x_rows = torch::cat({x_t, x_t.index_select(0, index)});
    const torch::Tensor t_rows = torch::cat({t, t.index_select(0, index.to(t.device()))});
    const torch::Tensor out = net->forward(x_rows, t_rows, plan->text_rows, plan->audio_rows);

    torch::Tensor x0 = out.narrow(0, 0, plan->batch).clone();
    const torch::Tensor with_text = x0.index_select(0, index);
    const torch::Tensor without_text = out.narrow(0, plan->batch, index.size(0));
    const torch::Tensor gamma = plan->mixed_gamma.to(out.options());
    x0.index_copy_(0, index, gamma * with_text + (1.0 - gamma) * without_text);
    return x0;
  };
}

}  // namespace ft
