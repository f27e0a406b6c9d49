// Training the denoiser (DESIGN §10; DESIGN notes §5.3–5.5): x̂0 prediction under the cosine
// schedule, masked Huber/MSE loss, AdamW, checkpoints into the model file.
#include "freetalker/train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <sstream>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/engine/threads.h"
#include "freetalker/train/caption_embeddings.h"
#include "distillation.h"

namespace ft {
namespace {

const char* loss_name(TrainingLoss loss) { return loss == TrainingLoss::huber ? "huber" : "mse"; }

torch::Device resolve_device(const std::string& requested) {
  if (requested == "cpu") return torch::kCPU;
  const bool cuda = torch::cuda::is_available();
  if (requested == "cuda" && !cuda)
    throw Error("trainer: device 'cuda' requested but CUDA is not available (this libtorch has no CUDA, or no GPU "
                "is visible); use device 'cpu' or 'auto'");
  return cuda ? torch::Device(torch::kCUDA) : torch::Device(torch::kCPU);
}

nlohmann::json config_json(const TrainerConfig& c) {
  nlohmann::json j = {{"dataset", c.dataset},         {"steps", c.steps},
          {"batch", c.batch},             {"window", c.window},
          {"learning_rate", c.learning_rate}, {"weight_decay", c.weight_decay},
          {"text_drop", c.text_drop},     {"loss", loss_name(c.loss)},
          {"checkpoint_every", c.checkpoint_every}, {"log_every", c.log_every},
          {"seed", c.seed},               {"device", c.device},
          {"threads", c.threads},         {"text_encoder", c.text_encoder},
          {"stats", c.stats},             {"speech_normalization", c.speech_normalization}};
  if (!c.distill_from.empty())
    j["distill"] = {{"teacher", c.distill_from}, {"steps", c.distill_steps}, {"substeps", c.distill_substeps}};
  if (c.distill_guidance > 0) j["distill"]["guidance"] = c.distill_guidance;
  if (c.noise_shift > 0) j["noise_shift"] = c.noise_shift;
  if (c.text_gain > 0) j["text_gain"] = c.text_gain;
  if (c.output_skip > 0) j["output_skip"] = c.output_skip;
  return j;
}

std::vector<float> to_floats(const torch::Tensor& tensor) {
  const torch::Tensor values = tensor.detach().to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
}

torch::Tensor to_tensor(const std::vector<float>& values) {
  return torch::tensor(values, torch::kFloat);  // copies
}

// Motion in the model's normalised space, once for the whole run: (x − mean) / std per dimension.
void normalise_motion(TrainingDataset& data, const std::vector<float>& mean, const std::vector<float>& std) {
  const Eigen::Map<const Eigen::RowVectorXf> mu(mean.data(), static_cast<Eigen::Index>(mean.size()));
  const Eigen::Map<const Eigen::RowVectorXf> sigma(std.data(), static_cast<Eigen::Index>(std.size()));
  for (auto& clip : data.clips)
    clip.motion = ((clip.motion.rowwise() - mu).array().rowwise() / sigma.array()).matrix();
}

struct Batch {
  torch::Tensor motion, audio, text, mask;  // [B, N, D], [B, N, A], [B, T], [B, N]
  std::vector<std::string> captions;        // builtin text: one per window, "" = ∅
};

enum class TextMode { builtin, precomputed, none };

// Windows padded with zeros (after normalisation) to the longest one; the mask marks the real rows.
// Missing audio and ∅ text stay zeros.
Batch make_batch(const TrainingDataset& data, std::mt19937_64& rng, const TrainerConfig& config, TextMode mode,
                 const AudioFeatureConfig& speech) {
  std::vector<TrainingWindow> windows;
  int frames = 1;
  for (int i = 0; i < config.batch; ++i) {
    windows.push_back(data.sample_window(rng, config.window, config.text_drop));
    frames = std::max(frames, windows.back().length);
  }
  const int64_t b = config.batch, n = frames;
  Batch batch{torch::zeros({b, n, data.motion_dim}), torch::zeros({b, n, data.audio_dim}),
              torch::zeros({b, data.text_dim}), torch::zeros({b, n}), std::vector<std::string>(std::size_t(b))};
  float* motion = batch.motion.data_ptr<float>();
  float* audio = batch.audio.data_ptr<float>();
  float* text = batch.text.data_ptr<float>();
  float* mask = batch.mask.data_ptr<float>();
  for (int64_t i = 0; i < b; ++i) {
    const TrainingWindow& w = windows[static_cast<std::size_t>(i)];
    const DatasetClip& clip = data.clips[static_cast<std::size_t>(w.clip)];
    // Rows are contiguous in the row-major matrices, so a window is one block copy.
    std::memcpy(motion + i * n * data.motion_dim, clip.motion.row(w.start).data(),
                sizeof(float) * static_cast<std::size_t>(w.length) * data.motion_dim);
    if (clip.audio.rows() > 0) {
      std::memcpy(audio + i * n * data.audio_dim, clip.audio.row(w.start).data(),
                  sizeof(float) * static_cast<std::size_t>(w.length) * data.audio_dim);
      if (speech.normalization == "span") standardise_speech(audio + i * n * data.audio_dim, w.length, data.audio_dim);
    }
    if (w.caption >= 0 && mode == TextMode::precomputed && w.caption < clip.text.rows())
      std::memcpy(text + i * data.text_dim, clip.text.row(w.caption).data(), sizeof(float) * data.text_dim);
    if (w.caption >= 0 && mode == TextMode::builtin && w.caption < static_cast<int>(clip.captions.size()))
      batch.captions[static_cast<std::size_t>(i)] = clip.captions[static_cast<std::size_t>(w.caption)];
    std::fill(mask + i * n, mask + i * n + w.length, 1.0f);
  }
  return batch;
}

void require_compatible(const ModelBundle& model, const TrainingDataset& data, const TrainerConfig& config) {
  const DenoiserConfig& m = model.config;
  const auto mismatch = [&](const char* field, int in_model, int in_data) {
    if (in_model != in_data)
      throw Error(config.model + ": cannot resume: the model's " + field + " is " + std::to_string(in_model) +
                  " but dataset '" + config.dataset + "' has " + std::to_string(in_data));
  };
  mismatch("motion_dim", m.motion_dim, data.motion_dim);
  mismatch("audio_dim", m.audio_dim, data.audio_dim);
  mismatch("text_dim", m.text_dim, data.text_dim);
}

int stored_step(const ModelBundle& model, const std::string& path) {
  const auto found = model.training.find("step");
  if (found == model.training.end()) return 0;
  if (!found->is_number_integer() || found->get<int64_t>() < 0 || found->get<int64_t>() > (1ll << 31) - 1)
    throw Error(path + ": training.step must be a non-negative integer, got " + found->dump());
  return found->get<int>();
}


TextMode choose_text_mode(const TrainerConfig& config, const TrainingDataset& data, const ModelBundle& model,
                          bool resumed) {
  bool text_rows = false, captions = false;
  for (const auto& clip : data.clips) {
    text_rows = text_rows || clip.text.rows() > 0;
    captions = captions || !clip.captions.empty();
  }
  const std::string& wanted = config.text_encoder;
  const std::string stored = model.text_encoder.value("type", std::string("none"));
  if (resumed && stored == "builtin") {
    if (wanted != "auto" && wanted != "builtin")
      throw Error(config.model + ": cannot resume with text_encoder '" + wanted + "': the model has a builtin encoder");
    return TextMode::builtin;
  }
  if (resumed && wanted == "builtin")
    throw Error(config.model + ": cannot resume with text_encoder 'builtin': the model was created without one");
  if (resumed && (wanted == "minilm" || wanted == "clip") && stored != wanted)
    throw Error(config.model + ": cannot resume with text_encoder '" + wanted + "': the model was created with '" + stored + "'");
  const auto need = [&](bool present, const char* what) {
    if (!present)
      throw Error("trainer: text_encoder '" + wanted + "' needs " + what + " in the training split of '" +
                  config.dataset + "'");
  };
  if (wanted == "builtin") return need(captions, "captions"), TextMode::builtin;
  // Frozen encoders: attach_caption_embeddings has already turned the captions into text rows.
  if (wanted == "minilm" || wanted == "clip" || stored == "minilm") return need(captions, "captions"), TextMode::precomputed;
  if (wanted == "precomputed") return need(text_rows, "text rows (precomputed embeddings)"), TextMode::precomputed;
  if (wanted == "none") return TextMode::none;
  if (text_rows) return TextMode::precomputed;
  if (captions && !resumed) return TextMode::builtin;
  return TextMode::none;
}

// The train split; its clips must already be at the model's frame rate.
TrainingDataset load_training_split(const TrainerConfig& config) {
  TrainingDataset data = TrainingDataset::load(config.dataset, "train");
  if (data.fps != kModelFps)
    throw Error(config.dataset + ": dataset is at " + std::to_string(data.fps) + " fps; the model runs at " +
                std::to_string(kModelFps) + " fps (convert the clips at " + std::to_string(kModelFps) + " fps)");
  return data;
}

// Where a run starts: the model file's weights and training history when it exists, else a new model.
struct StartingPoint {
  ModelBundle model;
  bool resumed = false;
  int step = 0;
  std::vector<double> losses;  // one per log interval so far
  std::vector<int> loss_steps; // the step each loss was logged at; shorter than losses for a record
                               // written before the steps were kept (those are not guessed)
  double wall_before = 0;      // seconds spent training before this run
};

// A resumed model asked for another noise shift keeps its weights and learns the new noise levels from
// here on; the record says from which step, so its loss curve reads right.
void retune_noise_shift(ModelBundle& model, const TrainerConfig& config, int step) {
  if (config.noise_shift <= 0 || config.noise_shift == model.config.noise_shift) return;
  if (!config.distill_from.empty() || model.card.contains("distillation"))
    throw Error(config.model + ": a distilled student keeps its teacher's noise schedule (noise_shift " +
                std::to_string(model.config.noise_shift) + ")");
  DenoiserConfig shifted = model.config;
  shifted.noise_shift = config.noise_shift;
  model.training["schedule_changes"].push_back(
      {{"step", step}, {"noise_shift_from", model.config.noise_shift}, {"noise_shift_to", config.noise_shift}});
  model.reshape(shifted);
}

// A resumed model asked for another text gain starts as the same function and learns text at the new
// pace from here on; the record says from which step.
void regain_text(ModelBundle& model, const TrainerConfig& config, int step) {
  if (config.text_gain <= 0 || config.text_gain == model.config.text_gain) return;
  model.training["text_gain_changes"].push_back(
      {{"step", step}, {"text_gain_from", model.config.text_gain}, {"text_gain_to", config.text_gain}});
  model.set_text_gain(config.text_gain);
}

// A resumed model asked for another output skip gain starts as the same function (ModelBundle::
// set_output_skip) and learns how much of x_t to pass through from here on; the record says from which step.
void regain_output_skip(ModelBundle& model, const TrainerConfig& config, int step) {
  if (config.output_skip <= 0 || config.output_skip == model.config.output_skip) return;
  model.training["output_skip_changes"].push_back(
      {{"step", step}, {"output_skip_from", model.config.output_skip}, {"output_skip_to", config.output_skip}});
  model.set_output_skip(config.output_skip);
}

StartingPoint resume_or_create(const TrainerConfig& config, const TrainingDataset& data) {
  StartingPoint start;
  start.resumed = std::filesystem::exists(config.model);
  ModelBundle& model = start.model;
  if (!start.resumed && !config.distill_from.empty()) {
    // A new student is its teacher's copy: weights, stats, text encoder and speech view; its own
    // training record starts at step 0. It counts as resumed for the text encoder (the teacher's).
    model = load_model(config.distill_from);
    require_compatible(model, data, config);
    model.denoiser->train();
    model.training = nlohmann::json::object();
    start.resumed = true;
    return start;
  }
  if (start.resumed) {
    model = load_model(config.model);
    require_compatible(model, data, config);
    start.step = stored_step(model, config.model);
    const auto history = model.training.find("losses");
    if (history != model.training.end() && history->is_array())
      for (const auto& value : *history)
        if (value.is_number()) start.losses.push_back(value.get<double>());
    const auto logged_at = model.training.find("loss_steps");
    if (logged_at != model.training.end() && logged_at->is_array() && logged_at->size() == start.losses.size())
      for (const auto& value : *logged_at) start.loss_steps.push_back(value.get<int>());
    const auto wall = model.training.find("wall_seconds");
    if (wall != model.training.end() && wall->is_number()) start.wall_before = wall->get<double>();
    retune_noise_shift(model, config, start.step);
    regain_text(model, config, start.step);
    regain_output_skip(model, config, start.step);
  } else {
    // The data decides the feature sizes; the caller's config decides the network's shape.
    DenoiserConfig shape = config.denoiser;
    if (config.noise_shift > 0) shape.noise_shift = config.noise_shift;
    if (config.text_gain > 0) shape.text_gain = config.text_gain;
    if (config.output_skip > 0) shape.output_skip = config.output_skip;
    shape.motion_dim = data.motion_dim;
    shape.audio_dim = data.audio_dim;
    shape.text_dim = data.text_dim;
    model = ModelBundle::create(shape, config.seed);
    if (config.stats == "windows") {
      std::vector<float> mean, std;
      data.compute_window_stats(config.window > 0 ? config.window : shape.max_frames, mean, std);
      model.mean = to_tensor(mean);
      model.std = to_tensor(std);
    } else {
      model.mean = to_tensor(data.mean);
      model.std = to_tensor(data.std);
    }
    model.card["stats"] = config.stats;
    model.card["data"] = config.dataset;
    model.audio = data.audio_features;
    model.audio.normalization = config.speech_normalization;
  }
  return start;
}

// The text encoder for `mode`: a resumed model's own, a new builtin one fitted to the training
// captions, or the CLIP tower the precomputed embeddings came from; else none.
TextEncoder text_encoder_for(const TrainerConfig& config, const TrainingDataset& data, const ModelBundle& model, bool resumed,
                             TextMode mode, std::optional<TextEncoder>& frozen) {
  if (frozen) return std::move(*frozen);
  const std::string stored = model.text_encoder.value("type", std::string());
  if (mode == TextMode::builtin) {
    if (resumed && stored == "builtin")
      return TextEncoder::from_bundle(model, std::filesystem::path(config.model).parent_path().string());
    std::vector<std::string> captions;
    for (const auto& clip : data.clips) captions.insert(captions.end(), clip.captions.begin(), clip.captions.end());
    return TextEncoder::builtin(captions, model.config.text_dim, config.builtin_text, config.seed);
  }
  if (mode == TextMode::precomputed && !config.clip_tower.empty()) {
    // Loading the tower now checks the paths and that its width matches the dataset's embeddings.
    TextEncoder tower = TextEncoder::clip(config.clip_tower, config.clip_bpe);
    if (tower.output_dim() != model.config.text_dim)
      throw Error(config.clip_tower + ": the tower gives " + std::to_string(tower.output_dim()) +
                  " values per prompt but dataset '" + config.dataset + "' has text_dim " + std::to_string(model.config.text_dim));
    return tower;
  }
  if (resumed && stored == "clip") {
    const std::string& file = std::filesystem::exists(config.model) ? config.model : config.distill_from;
    return TextEncoder::from_bundle(model, std::filesystem::path(file).parent_path().string());
  }
  return TextEncoder::none(model.config.text_dim);
}

// The frozen encoder the captions are read with (minilm asked for, clip asked for, or a resumed minilm
// model's own), else nothing.
std::optional<TextEncoder> frozen_text_encoder(const TrainerConfig& config) {
  if (config.text_encoder == "minilm") return TextEncoder::minilm();
  if (config.text_encoder == "clip") {
    if (config.clip_tower.empty())
      throw Error("trainer: text_encoder 'clip' needs clip_tower and clip_bpe (the CLIP text tower, tools/export_clip.py)");
    return TextEncoder::clip(config.clip_tower, config.clip_bpe);
  }
  const std::string& existing = std::filesystem::exists(config.model) ? config.model : config.distill_from;
  if (config.text_encoder == "auto" && !existing.empty() && std::filesystem::exists(existing)) {
    const ModelBundle stored = load_model(existing);
    if (stored.text_encoder.value("type", std::string()) == "minilm")
      return TextEncoder::from_bundle(stored, std::filesystem::path(existing).parent_path().string());
  }
  return std::nullopt;
}

// A guided distillation grows the student's γ input (once: a copy of the teacher or an unguided student);
// a guided student resumes only with its own γ range, so its card keeps meaning what it says.
void match_guidance_input(ModelBundle& model, const TrainerConfig& config) {
  const double stored = model.config.guidance_max;
  if (stored == 0 && config.distill_guidance > 0) return add_guidance_input(model, config.distill_guidance);
  if (stored == config.distill_guidance) return;
  std::ostringstream limit;
  limit << stored;
  throw Error(config.model + ": is a guided student for γ up to " + limit.str() + ": resume it with --distill-guidance " +
              limit.str());
}

// The config as run: window 0 stands for the model's max_frames.
TrainerConfig run_config(const TrainerConfig& config, const ModelBundle& model) {
  TrainerConfig run = config;
  if (run.window == 0) run.window = model.config.max_frames;
  if (run.window > model.config.max_frames)
    throw Error("trainer config: 'window' " + std::to_string(run.window) + " exceeds the model's max_frames " +
                std::to_string(model.config.max_frames));
  return run;
}

// Both networks on the device in training mode; returns what the optimiser updates (the text
// encoder's parameters are empty unless it is trainable).
std::vector<torch::Tensor> prepare_for_training(Denoiser& net, TextEncoder& text_encoder, const torch::Device& device) {
  net->to(device);
  net->train();
  text_encoder.to(device);
  text_encoder.train(true);
  std::vector<torch::Tensor> parameters = net->parameters();
  for (const torch::Tensor& p : text_encoder.parameters()) parameters.push_back(p);
  return parameters;
}

// The model's noise schedule's q(x_t | x0) = signal[t]·x0 + noise[t]·ε, on the device.
struct NoiseScales {
  torch::Tensor signal, noise;
  int steps = 0;  // t is drawn from [0, steps)
};

NoiseScales noise_scales(const DenoiserConfig& net, const torch::Device& device) {
  const NoiseSchedule schedule = net.noise_schedule();
  const auto on_device = [&](const std::vector<double>& values) {
    return torch::tensor(values, torch::kDouble).to(device, torch::kFloat);
  };
  NoiseScales scales;
  scales.signal = on_device(schedule.sqrt_alphas_cumprod);
  scales.noise = on_device(schedule.sqrt_one_minus_alphas_cumprod);
  scales.steps = net.diffusion_steps;
  return scales;
}

// One batch's loss: x0 noised to a random timestep per window, x̂0 predicted back, the mean over the
// real (masked) rows.
torch::Tensor denoising_loss(Denoiser& net, TextEncoder& text_encoder, const Batch& batch, TextMode text_mode,
                             const NoiseScales& scales, const TrainerConfig& config, const torch::Device& device,
                             int motion_dim) {
  const torch::Tensor x0 = batch.motion.to(device), audio = batch.audio.to(device),
                      mask = batch.mask.to(device).unsqueeze(-1);
  const torch::Tensor text =
      text_mode == TextMode::builtin ? text_encoder.encode(batch.captions, device) : batch.text.to(device);
  const torch::Tensor t = torch::randint(0, scales.steps, {config.batch},
                                         torch::TensorOptions().dtype(torch::kLong).device(device));
  const torch::Tensor noise = torch::randn_like(x0);
  const torch::Tensor x_t =
      scales.signal.index_select(0, t).view({-1, 1, 1}) * x0 + scales.noise.index_select(0, t).view({-1, 1, 1}) * noise;
  const torch::Tensor x0_hat = net->forward(x_t, t, text, audio);
  // Huber δ = 1 as the paper says (the official code trains with MSE; both are offered).
  const torch::Tensor per_value = config.loss == TrainingLoss::huber
                                      ? torch::smooth_l1_loss(x0_hat, x0, at::Reduction::None, 1.0)
                                      : (x0_hat - x0).square();
  return (per_value * mask).sum() / (mask.sum() * static_cast<double>(motion_dim));
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point from) { return std::chrono::duration<double>(Clock::now() - from).count(); }

// The steps since the last log line. Their losses are summed on the device, so a step does not wait
// for the GPU just to log.
struct LossInterval {
  torch::Tensor sum;
  int steps = 0;
  int first_step = 0;
  Clock::time_point start;

  void restart(int at_step) {
    sum.zero_();
    steps = 0;
    start = Clock::now();
    first_step = at_step;
  }
};

// The interval's mean loss. A diverged run stops here, so it never overwrites the last good checkpoint.
double interval_mean(const LossInterval& interval, int step, int saved_step, const std::string& model_path) {
  const double mean = interval.steps > 0 ? interval.sum.item<double>() / interval.steps : 0.0;
  if (!std::isfinite(mean))
    throw Error("training diverged at step " + std::to_string(step) + " (loss " + std::to_string(mean) + "); " +
                (saved_step >= 0 ? model_path + " keeps step " + std::to_string(saved_step)
                                 : std::string("no checkpoint was written")) +
                " — try a lower learning rate");
  return mean;
}

// A log or checkpoint event after `step`: the interval's mean loss and pace.
TrainingProgress step_event(const LossInterval& interval, int step, int saved_step, const TrainerConfig& config) {
  TrainingProgress event;
  event.step = step;
  event.total = config.steps;
  event.loss = interval_mean(interval, step, saved_step, config.model);
  const double elapsed = seconds_since(interval.start);
  event.steps_per_second = elapsed > 0 ? (step - interval.first_step) / elapsed : 0.0;
  event.eta_seconds = event.steps_per_second > 0 ? (config.steps - step) / event.steps_per_second : 0.0;
  return event;
}

// The model file with the training state at `at_step`: what a resumed run starts from.
void save_checkpoint(ModelBundle& model, const TextEncoder& text_encoder, const TrainerConfig& config, const TrainerConfig& run,
                     int at_step, const std::vector<double>& losses, const std::vector<int>& loss_steps,
                     double wall_seconds, const torch::Device& device, const std::vector<std::string>& captions) {
  // What earlier runs changed in the model (retune_noise_shift, regain_text, regain_output_skip) is kept across every later run.
  constexpr const char* kKeptRecords[] = {"schedule_changes", "text_gain_changes", "output_skip_changes"};
  nlohmann::json kept = nlohmann::json::object();
  for (const char* key : kKeptRecords)
    if (model.training.contains(key) && !model.training[key].empty()) kept[key] = model.training[key];
  model.training = {{"step", at_step},          {"losses", losses},
                    {"log_every", config.log_every}, {"config", config_json(run)},
                    {"wall_seconds", wall_seconds},
                    {"device", device.str()},   {"captions", captions}};
  model.training.update(kept);
  // A run that ends off a multiple of log_every logs its last, shorter interval too, so the curve's
  // x axis needs these steps; a record that lacks some of them keeps lacking them.
  if (loss_steps.size() == losses.size()) model.training["loss_steps"] = loss_steps;
  model.card["steps"] = at_step;
  text_encoder.store_in(model);
  save_model(config.model, model);
}

// The event before the first step: where the run starts, on what.
TrainingProgress starting_event(int step, const TrainerConfig& config, const torch::Device& device, const TrainingDataset& data,
                                TextMode text_mode, const TextEncoder& text_encoder) {
  TrainingProgress start;
  start.starting = true;
  start.step = step;
  start.total = config.steps;
  start.device = device.str();
  start.clips = static_cast<int>(data.clips.size());
  start.dataset_minutes = data.total_minutes();
  start.text_encoder = text_mode == TextMode::builtin ? "builtin" : text_mode == TextMode::none ? "none"
                       : text_encoder.frozen() ? text_encoder.type() : "precomputed";
  return start;
}

}  // namespace

void TrainerConfig::validate() const {
  const auto bad = [](const std::string& field, const std::string& why) {
    throw Error("trainer config: '" + field + "' " + why);
  };
  if (dataset.empty()) bad("dataset", "is empty (a dataset folder is needed)");
  if (model.empty()) bad("model", "is empty (a .ftm path to create or resume is needed)");
  if (steps < 1) bad("steps", "must be at least 1, got " + std::to_string(steps));
  if (batch < 1) bad("batch", "must be at least 1, got " + std::to_string(batch));
  if (window < 0) bad("window", "must be 0 (the model's max_frames) or positive, got " + std::to_string(window));
  if (!(learning_rate > 0 && std::isfinite(learning_rate))) bad("learning_rate", "must be a positive number");
  if (!(weight_decay >= 0 && std::isfinite(weight_decay))) bad("weight_decay", "must be a non-negative number");
  if (!(text_drop >= 0 && text_drop <= 1)) bad("text_drop", "must lie in [0, 1]");
  if (loss != TrainingLoss::huber && loss != TrainingLoss::mse) bad("loss", "must be huber or mse");
  if (checkpoint_every < 0) bad("checkpoint_every", "must be 0 (only at the end) or positive");
  if (log_every < 1) bad("log_every", "must be at least 1");
  if (device != "auto" && device != "cpu" && device != "cuda") bad("device", "must be auto, cpu or cuda, got '" + device + "'");
  if (threads < 0) bad("threads", "must be 0 (all cores) or positive");
  if (text_encoder != "auto" && text_encoder != "builtin" && text_encoder != "minilm" && text_encoder != "clip" &&
      text_encoder != "precomputed" && text_encoder != "none")
    bad("text_encoder", "must be auto, builtin, minilm, clip, precomputed or none, got '" + text_encoder + "'");
  if (clip_tower.empty() != clip_bpe.empty()) bad("clip_tower/clip_bpe", "must be given together");
  if (stats != "windows" && stats != "rows") bad("stats", "must be windows or rows, got '" + stats + "'");
  if (speech_normalization != "span" && speech_normalization != "none")
    bad("speech_normalization", "must be span or none, got '" + speech_normalization + "'");
  if (!distill_from.empty()) {
    if (distill_from == model) bad("distill_from", "must be another file than the student ('model')");
    if (!std::filesystem::exists(distill_from)) bad("distill_from", "names no file: '" + distill_from + "'");
    if (distill_steps < 2) bad("distill_steps", "must be at least 2, got " + std::to_string(distill_steps));
    if (distill_substeps < 2) bad("distill_substeps", "must be at least 2, got " + std::to_string(distill_substeps));
  }
  if (!(distill_guidance >= 0.0 && distill_guidance <= kGammaMax))
    bad("distill_guidance", "must be in [0, " + std::to_string(static_cast<int>(kGammaMax)) + "] (0 = per-branch distillation)");
  if (distill_guidance > 0 && distill_from.empty()) bad("distill_guidance", "needs distill_from (a teacher)");
  if (!(noise_shift == 0.0 || (noise_shift >= 1.0 && noise_shift <= kMaxNoiseShift)))
    bad("noise_shift", "must be 0 (the model's own) or in [1, " + std::to_string(static_cast<int>(kMaxNoiseShift)) + "]");
  if (!(text_gain >= 0.0 && text_gain <= kMaxTextGain))
    bad("text_gain", "must be 0 (the model's own) or in (0, " + std::to_string(static_cast<int>(kMaxTextGain)) + "]");
  if (!(output_skip >= 0.0 && output_skip <= kMaxTextGain))
    bad("output_skip", "must be 0 (the model's own) or in (0, " + std::to_string(static_cast<int>(kMaxTextGain)) + "]");
  builtin_text.validate();
  denoiser.validate();
}

TrainingReport train(const TrainerConfig& config, const std::function<void(const TrainingProgress&)>& progress,
                     const std::atomic<bool>* cancel) {
  config.validate();
  const torch::Device device = resolve_device(config.device);
  const ThreadCountScope threads(config.threads);  // 0 = all cores

  TrainingDataset data = load_training_split(config);
  std::optional<TextEncoder> frozen = frozen_text_encoder(config);
  CaptionEmbeddingReport caption_rows;
  if (frozen) caption_rows = attach_caption_embeddings(data, *frozen, config.dataset);
  const std::vector<std::string> captions = distinct_captions(data);
  StartingPoint start = resume_or_create(config, data);
  ModelBundle& model = start.model;
  if (config.distill_from.empty() && model.card.contains("distillation"))
    throw Error(config.model + ": is a distilled student (its card names its teacher and steps): resume it with "
                               "--distill-from and its teacher; plain training would leave a card that no longer holds");
  int step = start.step;
  std::vector<double>& losses = start.losses;
  const TextMode text_mode = choose_text_mode(config, data, model, start.resumed);
  TextEncoder text_encoder = text_encoder_for(config, data, model, start.resumed, text_mode, frozen);
  text_encoder.store_in(model);
  const TrainerConfig run = run_config(config, model);

  TrainingReport report;
  report.device = device.str();
  report.steps_done = report.start_step = step;
  report.losses = losses;
  if (step >= config.steps) return report;  // already trained that far: nothing to do, nothing rewritten
  if (!config.distill_from.empty()) match_guidance_input(model, config);

  normalise_motion(data, to_floats(model.mean), to_floats(model.std));
  Denoiser net = model.denoiser;
  torch::optim::AdamW optimizer(prepare_for_training(net, text_encoder, device),
                                torch::optim::AdamWOptions(config.learning_rate).weight_decay(config.weight_decay));
  const NoiseScales scales = noise_scales(model.config, device);
  std::optional<DistillationTeacher> teacher;
  if (!config.distill_from.empty()) {
    if (text_mode == TextMode::builtin)
      throw Error(config.model + ": cannot distil a model with a builtin text encoder (it trains with the "
                                 "denoiser; distillation needs a frozen one: minilm, clip or precomputed)");
    teacher = load_distillation_teacher(config.distill_from, config.distill_steps, config.distill_substeps, model, device,
                                        config.distill_guidance);
    model.card["distillation"] = {{"teacher", std::filesystem::path(config.distill_from).filename().string()},
                                  {"sampling", {{"method", "ddim"}, {"steps", config.distill_steps}}},
                                  {"substeps", config.distill_substeps}};
    if (config.distill_guidance > 0) model.card["distillation"]["guidance"] = {{"gamma_max", config.distill_guidance}};
  }

  // A resumed run must not replay the batches and noise of the steps before its checkpoint.
  const std::uint64_t seed = mix_seed(config.seed, static_cast<std::uint64_t>(step));
  std::mt19937_64 rng(seed);
  torch::manual_seed(seed);  // timesteps, noise and dropout (CPU and CUDA generators)

  const auto run_start = Clock::now();
  LossInterval interval{torch::zeros({}, torch::TensorOptions().device(device)), 0, step, run_start};
  int saved_step = std::filesystem::exists(config.model) ? step : -1;
  const auto save = [&](int at_step) {
    save_checkpoint(model, text_encoder, config, run, at_step, losses, start.loss_steps,
                    start.wall_before + seconds_since(run_start), device, captions);
    saved_step = at_step;
  };

  if (progress) {
    TrainingProgress event = starting_event(step, config, device, data, text_mode, text_encoder);
    if (text_encoder.frozen())
      event.text_note = "caption embeddings: " + std::to_string(caption_rows.cached) + " cached, " +
                        std::to_string(caption_rows.computed) + " computed" +
                        (caption_rows.file.empty() ? "" : " (" + caption_rows.file + ")") +
                        (caption_rows.note.empty() ? "" : "; " + caption_rows.note);
    progress(event);
  }
  while (step < config.steps) {
    if (cancel != nullptr && cancel->load()) {
      interval_mean(interval, step, saved_step, config.model);
      save(step);
      report.cancelled = true;
      break;
    }
    const Batch batch = make_batch(data, rng, run, text_mode, model.audio);
    const torch::Tensor loss =
        teacher ? distillation_loss(net, *teacher, batch.motion.to(device), batch.text.to(device), batch.audio.to(device),
                                    batch.mask.to(device).unsqueeze(-1))
                : denoising_loss(net, text_encoder, batch, text_mode, scales, config, device, data.motion_dim);
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();

    ++step;
    interval.sum += loss.detach();
    ++interval.steps;
    const bool log_now = step % config.log_every == 0 || step == config.steps;
    const bool checkpoint_now =
        (config.checkpoint_every > 0 && step % config.checkpoint_every == 0) || step == config.steps;
    if (!log_now && !checkpoint_now) continue;
    TrainingProgress event = step_event(interval, step, saved_step, config);
    if (log_now) {
      losses.push_back(event.loss);
      start.loss_steps.push_back(step);
      interval.restart(step);
    }
    if (checkpoint_now) save(step);
    event.checkpoint = checkpoint_now;
    if (progress) progress(event);
  }
  report.steps_done = step;
  report.losses = losses;
  return report;
}

}  // namespace ft
