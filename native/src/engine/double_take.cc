// DoubleTake (official-code-notes §6) on the sampler's hooks: handshakes on x̂0 in the first take,
// inpainted transition sandwiches in the second, rebuild and unfold.
#include "freetalker/double_take.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "freetalker/error.h"
#include "freetalker/threads.h"

namespace ft {
namespace {

// The second take's noise stream of a transition, apart from its first clip's first-take stream.
constexpr std::uint64_t kSecondTakeStream = 0x5EC0D7A4Eull;

// Each batch row draws from its own generator, so a clip's noise does not depend on its batch.
std::function<torch::Tensor(at::IntArrayRef)> per_item_noise(const std::vector<std::uint64_t>& seeds) {
  auto generators = std::make_shared<std::vector<at::Generator>>();
  for (std::uint64_t s : seeds) generators->push_back(at::detail::createCPUGenerator(s));
  return [generators](at::IntArrayRef shape) {
    std::vector<torch::Tensor> rows;
    for (auto& g : *generators) rows.push_back(torch::randn(shape.slice(1), g, torch::kFloat32));
    return torch::stack(rows);
  };
}

struct Job {
  int units_done = 0, units_total = 0;
};

torch::Tensor rows(const torch::Tensor& audio, int64_t from, int64_t count, int64_t padded_to) {
  torch::Tensor out = torch::zeros({padded_to, audio.size(1)}, audio.options());
  out.narrow(0, 0, count).copy_(audio.narrow(0, from, count));
  return out;
}

}  // namespace

void DoubleTakeConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) { throw Error("DoubleTake: '" + field + "' " + why); };
  if (handshake < 1) bad("handshake", "must be ≥ 1 frame");
  if (blend < 0) bad("blend", "must be ≥ 0");
  if (!(second_take_fraction > 0 && second_take_fraction <= 1)) bad("second_take_fraction", "must be in (0, 1]");
  if (max_batch < 1) bad("max_batch", "must be ≥ 1");
  sampler.validate();
}

torch::Tensor unfold_clips(const std::vector<torch::Tensor>& clips, int h) {
  int64_t total = 0;
  for (size_t i = 0; i < clips.size(); ++i) total += clips[i].size(0) - (i == 0 ? 0 : h);
  torch::Tensor out = torch::zeros({total, clips.at(0).size(1)}, clips[0].options());
  int64_t at = 0;
  for (size_t i = 0; i < clips.size(); ++i) {
    const int64_t from = i == 0 ? 0 : h, n = clips[i].size(0) - from;
    out.narrow(0, at, n).copy_(clips[i].narrow(0, from, n));
    at += n;
  }
  return out;
}

torch::Tensor double_take(Denoiser net, const NoiseSchedule& schedule, const std::vector<TakeClip>& clips,
                          const torch::Tensor& audio, const DoubleTakeConfig& config, const DoubleTakeHooks& hooks) {
  config.validate();
  const DenoiserConfig& model = net->config();
  const int h = config.handshake, b = config.blend, K = int(clips.size());
  if (K == 0) throw Error("DoubleTake: no clips");
  if (audio.dim() != 2 || audio.size(1) != model.audio_dim)
    throw Error("DoubleTake: audio must be [frames, " + std::to_string(model.audio_dim) + "]");
  const int64_t total = audio.size(0);
  for (int i = 0; i < K; ++i) {
    const TakeClip& c = clips[size_t(i)];
    const std::string name = "DoubleTake: clip " + std::to_string(i);
    if (c.length < 1 || c.length > model.max_frames)
      throw Error(name + " has " + std::to_string(c.length) + " frames; the model takes 1–" + std::to_string(model.max_frames));
    const int expected = i == 0 ? 0 : clips[size_t(i) - 1].start + clips[size_t(i) - 1].length - h;
    if (c.start != expected) throw Error(name + " starts at frame " + std::to_string(c.start) + ", expected " + std::to_string(expected));
    if (i > 0 && c.length < 2 * h + 2 * b + 10) throw Error(name + " is shorter than DoubleTake's minimum of 2h + 2b + 10 frames");
    if (i == 0 && K > 1 && c.length < 2 * h + b) throw Error(name + " is too short to hand over to the next clip");
    if (c.has_text && (!c.text.defined() || c.text.numel() != model.text_dim))
      throw Error(name + ": text must hold " + std::to_string(model.text_dim) + " values");
  }
  if (clips.back().start + clips.back().length != total)
    throw Error("DoubleTake: the clips end at frame " + std::to_string(clips.back().start + clips.back().length) +
                " but the audio has " + std::to_string(total) + " frames");

  const auto options = torch::TensorOptions().dtype(config.sampler.dtype).device(config.sampler.device);
  const torch::Tensor cond_audio = audio.to(options);
  const int D = model.motion_dim;
  const int steps1 = config.sampler.steps;
  const int steps2 = std::max(1, int(std::lround(config.second_take_fraction * steps1)));
  const int batches1 = (K + config.max_batch - 1) / config.max_batch;
  const int pairs = config.second_take && config.handshakes ? K - 1 : 0;
  const int batches2 = (pairs + config.max_batch - 1) / config.max_batch;
  Job job;
  job.units_total = steps1 * batches1 + steps2 * batches2;
  const auto step_hooks = [&](int take, int batch, int batches, int steps) {
    SampleHooks s;
    s.cancel = hooks.cancel;
    s.progress = [&, take, batch, batches, steps](const SampleProgress& p) {
      ++job.units_done;
      if (!hooks.progress) return;
      DoubleTakeProgress e;
      e.take = take;
      e.batch = batch;
      e.batches = batches;
      e.step = p.step;
      e.steps = steps;
      e.fraction = double(job.units_done) / job.units_total;
      hooks.progress(e);
    };
    return s;
  };

  // ---- First take: every clip, padded to the longest so a clip's result does not depend on its batch.
  int frames = 0;
  for (const TakeClip& c : clips) frames = std::max(frames, c.length);
  std::vector<torch::Tensor> first(static_cast<size_t>(K));
  std::vector<torch::Tensor> boundary_tail;  // per schedule index: the previous batch's last clip tail
  for (int batch = 0; batch * config.max_batch < K; ++batch) {
    const int lo = batch * config.max_batch, n = std::min(config.max_batch, K - lo);
    torch::Tensor text = torch::zeros({n, model.text_dim}, options), batch_audio = torch::zeros({n, frames, model.audio_dim}, options);
    std::vector<bool> has_text(static_cast<size_t>(n));
    std::vector<double> gamma(static_cast<size_t>(n));
    std::vector<std::uint64_t> seeds;
    for (int j = 0; j < n; ++j) {
      const TakeClip& c = clips[size_t(lo + j)];
      if (c.has_text) text[j].copy_(c.text.reshape({-1}).to(options));
      has_text[size_t(j)] = c.has_text;
      gamma[size_t(j)] = c.gamma;
      batch_audio[j].copy_(rows(cond_audio, c.start, c.length, frames));
      seeds.push_back(c.seed);
    }
    SampleHooks s = step_hooks(1, batch + 1, batches1, steps1);
    s.noise = per_item_noise(seeds);
    std::vector<torch::Tensor> tails(static_cast<size_t>(steps1));
    const bool continues = lo > 0;
    if (config.handshakes) s.edit_x0 = [&, lo, n, continues](torch::Tensor& x0, int k) {
      torch::NoGradGuard no_grad;
      if (continues) x0[0].narrow(0, 0, h).copy_(boundary_tail.at(size_t(k)));
      const torch::Tensor alpha = (torch::arange(h, options) / double(h)).unsqueeze(1);
      for (int j = 1; j < n; ++j) {
        const int prev_len = clips[size_t(lo + j - 1)].length;
        torch::Tensor tail = x0[j - 1].narrow(0, prev_len - h, h), head = x0[j].narrow(0, 0, h);
        const torch::Tensor blended = (1 - alpha) * tail + alpha * head;
        tail.copy_(blended);
        head.copy_(blended);
      }
      tails[size_t(k)] = x0[n - 1].narrow(0, clips[size_t(lo + n - 1)].length - h, h).clone();
    };
    SamplerConfig sampler = config.sampler;
    sampler.start_fraction = 1.0;
    const torch::Tensor out = sample(guided_predictor(net, {text, has_text, batch_audio, gamma}), {n, frames, D}, schedule,
                                     sampler, s);
    for (int j = 0; j < n; ++j) first[size_t(lo + j)] = out[j].narrow(0, 0, clips[size_t(lo + j)].length).clone();
    boundary_tail = std::move(tails);
  }
  boundary_tail.clear();

  // ---- Second take over each transition: [W rows of clip i | handshake | W rows of clip i+1].
  // Every sandwich is built from the first take as it was (as the official code does); the regenerated
  // rows of each transition (b + h + b of them) are kept aside and written back after the last batch,
  // so no second copy of the whole take is needed.
  std::vector<torch::Tensor>& out = first;
  std::vector<torch::Tensor> regenerated(static_cast<size_t>(pairs));
  if (pairs > 0) {
    std::vector<int> width(static_cast<size_t>(pairs));
    int sandwich = 0;
    for (int i = 0; i < pairs; ++i) {
      const int w = std::min({(model.max_frames - h) / 2, clips[size_t(i)].length - 2 * h, clips[size_t(i) + 1].length - 2 * h});
      if (w < b) throw Error("DoubleTake: clips " + std::to_string(i) + " and " + std::to_string(i + 1) + " are too short for the blend");
      width[size_t(i)] = w;
      sandwich = std::max(sandwich, 2 * w + h);
    }
    for (int batch = 0; batch * config.max_batch < pairs; ++batch) {
      const int lo = batch * config.max_batch, n = std::min(config.max_batch, pairs - lo);
      torch::Tensor target = torch::zeros({n, sandwich, D}, options), mask = torch::ones({n, sandwich, 1}, options);
      torch::Tensor batch_audio = torch::zeros({n, sandwich, model.audio_dim}, options);
      std::vector<std::uint64_t> seeds;
      for (int j = 0; j < n; ++j) {
        const int i = lo + j, w = width[size_t(i)], len = clips[size_t(i)].length;
        target[j].narrow(0, 0, w + h).copy_(first[size_t(i)].narrow(0, len - h - w, w + h));
        target[j].narrow(0, w + h, w).copy_(first[size_t(i) + 1].narrow(0, h, w));
        for (int r = 0; r < b; ++r) {
          mask[j][w - b + r][0] = 0.85 - 0.085 * r;  // the official ramps
          mask[j][w + h + r][0] = 0.085 * r;
        }
        batch_audio[j].narrow(0, 0, 2 * w + h).copy_(cond_audio.narrow(0, clips[size_t(i)].start + len - h - w, 2 * w + h));
        seeds.push_back(mix_seed(clips[size_t(i)].seed, kSecondTakeStream));
      }
      SampleHooks s = step_hooks(2, batch + 1, batches2, steps2);
      s.noise = per_item_noise(seeds);
      s.inpaint_mask = mask;
      s.inpaint_target = target;
      s.x_start = target;
      SamplerConfig sampler = config.sampler;
      sampler.start_fraction = config.second_take_fraction;
      // Speech-only guidance, as the official second take (text zeroed, scale 0).
      const GuidedConditions speech{torch::zeros({n, model.text_dim}, options), std::vector<bool>(size_t(n), false),
                                    batch_audio, std::vector<double>(size_t(n), 0.0)};
      const torch::Tensor second = sample(guided_predictor(net, speech), {n, sandwich, D}, schedule, sampler, s);
      for (int j = 0; j < n; ++j) regenerated[size_t(lo + j)] = second[j].narrow(0, width[size_t(lo + j)] - b, 2 * b + h).clone();
    }
    for (int i = 0; i < pairs; ++i) {
      const int len = clips[size_t(i)].length;
      const torch::Tensor& r = regenerated[size_t(i)];  // rows: b before, h handshake, b after
      out[size_t(i)].narrow(0, len - h - b, b + h).copy_(r.narrow(0, 0, b + h));
      out[size_t(i) + 1].narrow(0, 0, h + b).copy_(r.narrow(0, b, h + b));
    }
  }
  return unfold_clips(out, h);
}

}  // namespace ft
