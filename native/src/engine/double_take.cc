// DoubleTake (DESIGN notes §6) on the sampler's hooks: handshakes on x̂0 in the first take,
// inpainted transition sandwiches in the second, rebuild and unfold.
#include "freetalker/engine/double_take.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/threads.h"

namespace ft {
namespace {

// The second take's noise stream of a transition, apart from its first clip's first-take stream.
constexpr std::uint64_t kSecondTakeStream = 0x5EC0D7A4Eull;

// The clips must chain, fit the model and be long enough for the handshakes and blends (double_take.h).
void check_clips(const std::vector<TakeClip>& clips, const DoubleTakeIo& io, const DoubleTakeConfig& config,
                 const DenoiserConfig& model) {
  const int h = config.handshake, b = config.blend, K = int(clips.size());
  if (K == 0) throw Error("DoubleTake: no clips");
  if (!io.audio || !io.emit) throw Error("DoubleTake: io needs an audio source and an emit sink");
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
  if (io.keep_mask.defined() != io.keep_target.defined())
    throw Error("DoubleTake: io.keep_target and io.keep_mask go together");
  if (io.keep_mask.defined() &&
      (io.keep_target.dim() != 2 || io.keep_target.size(0) != io.total || io.keep_target.size(1) != model.motion_dim ||
       io.keep_mask.dim() != 2 || io.keep_mask.size(0) != io.total ||
       (io.keep_mask.size(1) != 1 && io.keep_mask.size(1) != model.motion_dim)))
    throw Error("DoubleTake: the constraint must be [total, " + std::to_string(model.motion_dim) + "] and [total, 1] or [total, " +
                std::to_string(model.motion_dim) + "]");
  if (clips.back().start + clips.back().length != io.total)
    throw Error("DoubleTake: the clips end at frame " + std::to_string(clips.back().start + clips.back().length) +
                " but the audio has " + std::to_string(io.total) + " frames");
}

// The sizes of a run, fixed before its first window.
struct TakePlan {
  int steps1 = 0, steps2 = 0;  // denoising steps of the first and the second take
  int pairs = 0;               // transitions that get a second take
  int frames = 0;              // first-take rows: the longest clip (padding: a clip's result is batch-independent)
  int sandwich = 0;            // second-take rows: the widest transition, 2w + h
  std::vector<int> width;      // per transition: w, the rows of each clip beside the handshake
  int windows = 0;             // of max_batch clips
  int batches2 = 0;            // windows with a second take
};

TakePlan plan_takes(const std::vector<TakeClip>& clips, const DoubleTakeConfig& config, const DenoiserConfig& model) {
  const int h = config.handshake, b = config.blend, K = int(clips.size());
  TakePlan plan;
  plan.steps1 = config.sampler.steps;
  plan.steps2 = std::max(1, int(std::lround(config.second_take_fraction * plan.steps1)));
  plan.pairs = config.second_take && config.handshakes ? K - 1 : 0;
  plan.width.resize(static_cast<size_t>(std::max(plan.pairs, 0)));
  for (const TakeClip& c : clips) plan.frames = std::max(plan.frames, c.length);
  for (int i = 0; i < plan.pairs; ++i) {
    const int w = std::min({(model.max_frames - h) / 2, clips[size_t(i)].length - 2 * h, clips[size_t(i) + 1].length - 2 * h});
    if (w < b) throw Error("DoubleTake: clips " + std::to_string(i) + " and " + std::to_string(i + 1) + " are too short for the blend");
    plan.width[size_t(i)] = w;
    plan.sandwich = std::max(plan.sandwich, 2 * w + h);
  }
  plan.windows = (K + config.max_batch - 1) / config.max_batch;
  for (int window = 0; window < plan.windows; ++window) {
    const int lo = window * config.max_batch, n = std::min(config.max_batch, K - lo);
    if (std::min(lo + n - 2, plan.pairs - 1) >= std::max(0, lo - 1)) ++plan.batches2;
  }
  return plan;
}

// One run through the windows: the first take of a window's clips, the second take of the transitions
// whose two clips are now sampled, then every clip whose transitions are done is written out and dropped.
class TakeRun {
 public:
  TakeRun(Denoiser net, const NoiseSchedule& schedule, const std::vector<TakeClip>& clips, const DoubleTakeIo& io,
          const DoubleTakeConfig& config, const DoubleTakeHooks& hooks)
      : net_(net), schedule_(schedule), clips_(clips), io_(io), config_(config), hooks_(hooks), model_(net->config()),
        options_(torch::TensorOptions().dtype(config.sampler.dtype).device(config.sampler.device)),
        h_(config.handshake), b_(config.blend), K_(int(clips.size())), D_(model_.motion_dim),
        plan_(plan_takes(clips, config, model_)), first_(static_cast<size_t>(K_)),
        regenerated_(static_cast<size_t>(std::max(plan_.pairs, 0))) {
    units_total_ = plan_.steps1 * plan_.windows + plan_.steps2 * plan_.batches2;
  }

  int windows() const { return plan_.windows; }
  void first_take(int window, int lo, int n);
  void second_take(int lo, int n);
  void emit_finished(int lo, int n);

 private:
  torch::Tensor audio_rows(int from, int count) const;
  SampleHooks step_hooks(int take, int batch, int batches, int steps);
  void blend_handshakes(torch::Tensor& x0, int k, int lo, int n, std::vector<torch::Tensor>& tails) const;
  void constrain_clips(SampleHooks& s, int lo, int n) const;
  void constrain_sandwiches(torch::Tensor& target, torch::Tensor& mask, int p0, int count) const;

  Denoiser net_;
  const NoiseSchedule& schedule_;
  const std::vector<TakeClip>& clips_;
  const DoubleTakeIo& io_;
  const DoubleTakeConfig& config_;
  const DoubleTakeHooks& hooks_;
  const DenoiserConfig& model_;
  const torch::TensorOptions options_;
  const int h_, b_, K_, D_;
  const TakePlan plan_;
  int units_done_ = 0, units_total_ = 0;  // network evaluations, for DoubleTakeProgress::fraction
  std::vector<torch::Tensor> first_;      // per clip: its first take, until it is emitted
  // Second-take rows of transition i (b before, h handshake, b after), written into clips i and i + 1
  // only when those are emitted, so every sandwich is built from the first take as it was (as the
  // official code does).
  std::vector<torch::Tensor> regenerated_;
  std::vector<torch::Tensor> boundary_tail_;  // per schedule index: the previous window's last clip tail
  int emitted_ = 0, batch2_ = 0;
};

torch::Tensor TakeRun::audio_rows(int from, int count) const {
  const torch::Tensor r = io_.audio(from, count);
  if (r.dim() != 2 || r.size(0) != count || r.size(1) != model_.audio_dim)
    throw Error("DoubleTake: the audio source returned the wrong shape for rows " + std::to_string(from) + "+" +
                std::to_string(count));
  return r.to(options_);
}

SampleHooks TakeRun::step_hooks(int take, int batch, int batches, int steps) {
  SampleHooks s;
  s.cancel = hooks_.cancel;
  s.progress = [this, take, batch, batches, steps](const SampleProgress& p) {
    ++units_done_;
    if (!hooks_.progress) return;
    DoubleTakeProgress e;
    e.take = take;
    e.batch = batch;
    e.batches = batches;
    e.step = p.step;
    e.steps = steps;
    e.fraction = double(units_done_) / units_total_;
    hooks_.progress(e);
  };
  return s;
}

// After every denoising step (schedule index k) of a window's first take: the window's first clip
// takes over the previous window's tail, then each handshake is blended linearly from the earlier
// clip (α = 0) to the later one (α = 1). The last clip's tail is kept for the next window.
void TakeRun::blend_handshakes(torch::Tensor& x0, int k, int lo, int n, std::vector<torch::Tensor>& tails) const {
  torch::NoGradGuard no_grad;
  if (lo > 0) x0[0].narrow(0, 0, h_).copy_(boundary_tail_.at(size_t(k)));
  const torch::Tensor alpha = (torch::arange(h_, options_) / double(h_)).unsqueeze(1);
  for (int j = 1; j < n; ++j) {
    const int prev_len = clips_[size_t(lo + j - 1)].length;
    torch::Tensor tail = x0[j - 1].narrow(0, prev_len - h_, h_), head = x0[j].narrow(0, 0, h_);
    const torch::Tensor blended = (1 - alpha) * tail + alpha * head;
    tail.copy_(blended);
    head.copy_(blended);
  }
  tails[size_t(k)] = x0[n - 1].narrow(0, clips_[size_t(lo + n - 1)].length - h_, h_).clone();
}

// The io's constraint as the first take's inpainting of clips lo .. lo + n − 1 (padding rows are free).
void TakeRun::constrain_clips(SampleHooks& s, int lo, int n) const {
  if (!io_.keep_mask.defined()) return;
  torch::Tensor target = torch::zeros({n, plan_.frames, D_}, options_),
                mask = torch::zeros({n, plan_.frames, io_.keep_mask.size(1)}, options_);
  for (int j = 0; j < n; ++j) {
    const TakeClip& c = clips_[size_t(lo + j)];
    target[j].narrow(0, 0, c.length).copy_(io_.keep_target.narrow(0, c.start, c.length));
    mask[j].narrow(0, 0, c.length).copy_(io_.keep_mask.narrow(0, c.start, c.length));
  }
  s.inpaint_mask = mask;
  s.inpaint_target = target;
}

// The io's constraint applied after a sandwich's own masks, folded into one mask and target:
// (1 − m_c)·((1 − m_s)·x + m_s·t_s) + m_c·t_c = (1 − M)·x + M·T with M = 1 − (1 − m_c)(1 − m_s).
void TakeRun::constrain_sandwiches(torch::Tensor& target, torch::Tensor& mask, int p0, int count) const {
  if (!io_.keep_mask.defined()) return;
  for (int j = 0; j < count; ++j) {
    const int i = p0 + j, w = plan_.width[size_t(i)], len = clips_[size_t(i)].length;
    const int from = clips_[size_t(i)].start + len - h_ - w, rows = 2 * w + h_;
    const torch::Tensor mc = io_.keep_mask.narrow(0, from, rows).to(options_), tc = io_.keep_target.narrow(0, from, rows).to(options_);
    torch::Tensor ms = mask[j].narrow(0, 0, rows), ts = target[j].narrow(0, 0, rows);
    const torch::Tensor combined = 1 - (1 - mc) * (1 - ms);
    const torch::Tensor folded = ((1 - mc) * ms * ts + mc * tc) / combined.clamp_min(1e-12);
    ts.copy_(folded);
    ms.copy_(combined);
  }
}

// The first take of clips lo .. lo + n − 1, in one batch.
void TakeRun::first_take(int window, int lo, int n) {
  torch::Tensor text = torch::zeros({n, model_.text_dim}, options_), batch_audio = torch::zeros({n, plan_.frames, model_.audio_dim}, options_);
  std::vector<bool> has_text(static_cast<size_t>(n));
  std::vector<double> gamma(static_cast<size_t>(n));
  std::vector<std::uint64_t> seeds;
  for (int j = 0; j < n; ++j) {
    const TakeClip& c = clips_[size_t(lo + j)];
    if (c.has_text) text[j].copy_(c.text.reshape({-1}).to(options_));
    has_text[size_t(j)] = c.has_text;
    gamma[size_t(j)] = c.gamma;
    batch_audio[j].narrow(0, 0, c.length).copy_(audio_rows(c.start, c.length));
    seeds.push_back(c.seed);
  }
  SampleHooks s = step_hooks(1, window + 1, plan_.windows, plan_.steps1);
  s.noise = per_item_noise(seeds);
  constrain_clips(s, lo, n);
  std::vector<torch::Tensor> tails(static_cast<size_t>(plan_.steps1));
  if (config_.handshakes || io_.steer)
    s.edit_x0 = [this, lo, n, &tails](torch::Tensor& x0, int k) {
      if (config_.handshakes) blend_handshakes(x0, k, lo, n, tails);
      if (!io_.steer) return;
      torch::NoGradGuard no_grad;
      for (int j = 0; j < n; ++j) io_.steer(clips_[size_t(lo + j)].start, x0[j].narrow(0, 0, clips_[size_t(lo + j)].length));
    };
  SamplerConfig sampler = config_.sampler;
  sampler.start_fraction = 1.0;
  if (sampler.weighted_smoothing > 0.0) s.smoothing_weight = speech_smoothing_weight(batch_audio);
  const torch::Tensor sampled = sample(guided_predictor(net_, {text, has_text, batch_audio, gamma, config_.speech_guidance, config_.speech_guidance_from,
                                                                config_.text_guidance_from}), {n, plan_.frames, D_},
                                       schedule_, sampler, s);
  for (int j = 0; j < n; ++j) first_[size_t(lo + j)] = sampled[j].narrow(0, 0, clips_[size_t(lo + j)].length).clone();
  boundary_tail_ = std::move(tails);
}

// The second take of the transitions between sampled clips, in one batch of sandwiches:
// [w rows of clip i | handshake | w rows of clip i+1], re-noised and regenerated under soft masks.
void TakeRun::second_take(int lo, int n) {
  const int p0 = std::max(0, lo - 1), p1 = std::min(lo + n - 2, plan_.pairs - 1), count = p1 - p0 + 1;
  if (count <= 0) return;
  const int h = h_, b = b_, sandwich = plan_.sandwich;
  // One mask column, or one per channel when the io's constraint keeps channels apart.
  const int64_t mask_width = io_.keep_mask.defined() ? io_.keep_mask.size(1) : 1;
  torch::Tensor target = torch::zeros({count, sandwich, D_}, options_), mask = torch::ones({count, sandwich, mask_width}, options_);
  torch::Tensor pair_audio = torch::zeros({count, sandwich, model_.audio_dim}, options_);
  std::vector<std::uint64_t> pair_seeds;
  for (int j = 0; j < count; ++j) {
    const int i = p0 + j, w = plan_.width[size_t(i)], len = clips_[size_t(i)].length;
    target[j].narrow(0, 0, w + h).copy_(first_[size_t(i)].narrow(0, len - h - w, w + h));
    target[j].narrow(0, w + h, w).copy_(first_[size_t(i) + 1].narrow(0, h, w));
    for (int r = 0; r < b; ++r) {
      mask[j][w - b + r].fill_(0.85 - 0.085 * r);  // the official ramps
      mask[j][w + h + r].fill_(0.085 * r);
    }
    pair_audio[j].narrow(0, 0, 2 * w + h).copy_(audio_rows(clips_[size_t(i)].start + len - h - w, 2 * w + h));
    pair_seeds.push_back(mix_seed(clips_[size_t(i)].seed, kSecondTakeStream));
  }
  // The re-noising starts from the first take as it is, before the constraint is folded into the target.
  const torch::Tensor first_take_rows = io_.keep_mask.defined() ? target.clone() : target;
  constrain_sandwiches(target, mask, p0, count);
  SampleHooks s2 = step_hooks(2, ++batch2_, plan_.batches2, plan_.steps2);
  s2.noise = per_item_noise(pair_seeds);
  s2.inpaint_mask = mask;
  s2.inpaint_target = target;
  s2.x_start = first_take_rows;
  SamplerConfig sampler2 = config_.sampler;
  sampler2.start_fraction = config_.second_take_fraction;
  if (sampler2.weighted_smoothing > 0.0) s2.smoothing_weight = speech_smoothing_weight(pair_audio);
  // Speech-only guidance, as the official second take (text zeroed, scale 0).
  const GuidedConditions speech{torch::zeros({count, model_.text_dim}, options_), std::vector<bool>(size_t(count), false),
                                pair_audio, std::vector<double>(size_t(count), 0.0), config_.speech_guidance,
                                config_.speech_guidance_from};
  const torch::Tensor second = sample(guided_predictor(net_, speech), {count, sandwich, D_}, schedule_, sampler2, s2);
  for (int j = 0; j < count; ++j)
    regenerated_[size_t(p0 + j)] = second[j].narrow(0, plan_.width[size_t(p0 + j)] - b, 2 * b + h).clone();
}

// Every clip whose transitions are done, rebuilt from its regenerated transitions and unfolded (the
// window's last clip waits for the next window's second take).
void TakeRun::emit_finished(int lo, int n) {
  const int h = h_, b = b_, pairs = plan_.pairs;
  const int last_final = lo + n == K_ || pairs == 0 ? lo + n - 1 : lo + n - 2;
  for (; emitted_ <= last_final; ++emitted_) {
    const int c = emitted_, len = clips_[size_t(c)].length;
    torch::Tensor& clip = first_[size_t(c)];
    if (pairs > 0 && c > 0) clip.narrow(0, 0, h + b).copy_(regenerated_[size_t(c) - 1].narrow(0, b, h + b));
    if (pairs > 0 && c < K_ - 1) clip.narrow(0, len - h - b, b + h).copy_(regenerated_[size_t(c)].narrow(0, 0, b + h));
    const int from = c == 0 ? 0 : h;  // unfold: clip c's first h rows are clip c−1's handshake
    io_.emit(clips_[size_t(c)].start + from, clip.narrow(0, from, len - from));
    clip = torch::Tensor();
    if (pairs > 0 && c > 0) regenerated_[size_t(c) - 1] = torch::Tensor();
  }
}

}  // namespace

void DoubleTakeConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) { throw Error("DoubleTake: '" + field + "' " + why); };
  if (handshake < 1) bad("handshake", "must be ≥ 1 frame");
  if (blend < 0) bad("blend", "must be ≥ 0");
  if (!(second_take_fraction > 0 && second_take_fraction <= 1)) bad("second_take_fraction", "must be in (0, 1]");
  if (max_batch < 1) bad("max_batch", "must be ≥ 1");
  if (!(speech_guidance >= 0 && std::isfinite(speech_guidance))) bad("speech_guidance", "must be a finite number ≥ 0");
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
  const int audio_dim = net->config().audio_dim;
  if (audio.dim() != 2 || audio.size(1) != audio_dim)
    throw Error("DoubleTake: audio must be [frames, " + std::to_string(audio_dim) + "]");
  const torch::Tensor source = audio.to(torch::kCPU, torch::kFloat32).contiguous();
  torch::Tensor result;
  DoubleTakeIo io;
  io.total = int(audio.size(0));
  io.audio = [&](int from, int count) { return source.narrow(0, from, count); };
  io.emit = [&](int from, const torch::Tensor& rows) {
    if (!result.defined()) result = torch::zeros({io.total, rows.size(1)}, rows.options());
    result.narrow(0, from, rows.size(0)).copy_(rows);
  };
  double_take(net, schedule, clips, io, config, hooks);
  return result;
}

void double_take(Denoiser net, const NoiseSchedule& schedule, const std::vector<TakeClip>& clips, const DoubleTakeIo& io,
                 const DoubleTakeConfig& config, const DoubleTakeHooks& hooks) {
  config.validate();
  check_clips(clips, io, config, net->config());
  // The talk goes through in windows of max_batch clips, so memory holds about two windows however
  // long the talk.
  TakeRun run(net, schedule, clips, io, config, hooks);
  const int K = int(clips.size());
  for (int window = 0; window < run.windows(); ++window) {
    const int lo = window * config.max_batch, n = std::min(config.max_batch, K - lo);
    run.first_take(window, lo, n);
    run.second_take(lo, n);
    run.emit_finished(lo, n);
  }
}

}  // namespace ft
