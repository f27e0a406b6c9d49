// evaluate(): held-out items → every subject → DESIGN §15 metrics as JSON (evaluation.h).
#include "freetalker/eval/evaluation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <set>

#include "base/json_checks.h"
#include "eval/evaluation_internal.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/assets.h"
#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/conditions/text_tokenizer.h"
#include "freetalker/eval/action_classifier.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

using nlohmann::json;
using eval_internal::EvalPlan;
using eval_internal::HeldOutItem;
using eval_internal::decode_positions;
using eval_internal::score_gamma_sweep;
using eval_internal::score_held_out;
using eval_internal::score_phrasings;
using eval_internal::score_seams;
using eval_internal::set_metrics;

using Prompts = std::map<std::string, std::vector<std::string>>;  // action → sentences

struct Labels {
  std::map<std::string, std::string> action;  // clip id → "wave_left" / "speech" / "speech+walk_left"
};

Labels load_labels(const std::string& dir) {
  Labels labels;
  const std::filesystem::path path = std::filesystem::path(dir) / "labels.json";
  if (!std::filesystem::exists(path)) return labels;
  std::ifstream in(path);
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.contains("clips") || !j["clips"].is_array()) throw Error(path.string() + ": needs a 'clips' array");
  for (const json& c : j["clips"]) {
    if (!c.contains("id")) throw Error(path.string() + ": every clip needs an 'id'");
    // Converters add their own entries (source_labels.h: the source's raw label and caption, no
    // choreographer actions): they are not classifier classes.
    if (!c.contains("actions")) continue;
    std::vector<std::string> actions = c["actions"].get<std::vector<std::string>>();
    std::string label;
    for (const auto& a : actions) label += (label.empty() ? "" : "+") + a;
    labels.action[c["id"].get<std::string>()] = label;
  }
  return labels;
}

Prompts load_prompts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the held-out prompts file (" + os_error_text(errno) + ")");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  json_checks::reject_unknown_keys(j, {"format", "version", "description", "prompts"}, path);
  if (j.value("format", "") != "freetalker-eval-prompts") throw Error(path + ": 'format' must be \"freetalker-eval-prompts\"");
  if (!j.contains("prompts") || !j["prompts"].is_object()) throw Error(path + ": needs a 'prompts' object (action → sentences)");
  Prompts prompts;
  for (const auto& [action, list] : j["prompts"].items()) {
    if (!list.is_array() || list.empty()) throw Error(path + ": prompts of '" + action + "' must be a non-empty array of strings");
    prompts[action] = list.get<std::vector<std::string>>();
  }
  return prompts;
}

Matrix to_double(const MatrixF& m) { return m.cast<double>(); }

int quantized_frames(int rows, const EvalConfig& config) {
  const int frames = std::min(rows, config.max_frames);
  return frames - frames % config.frame_quantum;
}

std::string label_of(const Labels& labels, const std::string& id) {
  const auto it = labels.action.find(id);
  return it == labels.action.end() ? std::string() : it->second;
}

// Whether the classifier can judge `label` (nothing is known without one).
bool known(const ActionClassifier* classifier, const std::string& label) {
  return classifier && classifier->class_index(label) >= 0;
}

// The classifier, on the train split's labelled clips (capped per class, first ones by index).
// Without labels (a converted real corpus) there is none: the classifier's stages are skipped and
// the rest still runs.
std::optional<ActionClassifier> train_classifier(const TrainingDataset& train, const Labels& labels,
                                                 const Skeleton& skeleton, const EvalConfig& config) {
  std::map<std::string, int> taken;
  std::vector<Matrix> clips;
  std::vector<std::string> clip_labels;
  for (const DatasetClip& clip : train.clips) {
    const std::string label = label_of(labels, clip.id);
    if (label.empty() || label.find('+') != std::string::npos) continue;   // single-action clips only
    const int frames = quantized_frames(int(clip.motion.rows()), config);
    if (frames < config.frame_quantum || taken[label] >= config.classifier_clips_per_class) continue;
    ++taken[label];
    clips.push_back(decode_positions(skeleton, to_double(clip.motion.topRows(frames))));
    clip_labels.push_back(label);
  }
  if (taken.size() < 2) return std::nullopt;
  return ActionClassifier::train(clips, clip_labels, kModelFps);
}

// Held-out items: per source, clips shuffled by the seed, the first clips_per_source (in index order).
// speech_only gets the items with speech and no other action (the γ sweep's clips).
std::vector<HeldOutItem> held_out_items(const TrainingDataset& held, const Labels& labels, const Skeleton& skeleton,
                                        const EvalConfig& config, std::vector<size_t>& speech_only) {
  std::map<std::string, std::vector<size_t>> by_source;
  for (size_t i = 0; i < held.clips.size(); ++i)
    if (quantized_frames(int(held.clips[i].motion.rows()), config) >= config.frame_quantum) by_source[held.clips[i].source].push_back(i);
  std::vector<HeldOutItem> items;
  for (auto& [source, indices] : by_source) {
    std::mt19937_64 rng(mix_seed(config.seed, fnv1a_32(source)));   // fnv: the same on every platform
    std::shuffle(indices.begin(), indices.end(), rng);
    if (config.clips_per_source > 0 && int(indices.size()) > config.clips_per_source) indices.resize(size_t(config.clips_per_source));
    std::sort(indices.begin(), indices.end());
    for (size_t i : indices) {
      const DatasetClip& clip = held.clips[i];
      HeldOutItem item;
      item.id = clip.id;
      item.source = clip.source;
      item.action = label_of(labels, clip.id);
      const int frames = quantized_frames(int(clip.motion.rows()), config);
      item.request.frames = frames;
      item.request.seed = mix_seed(config.seed, items.size());
      if (!clip.captions.empty()) item.request.text = clip.captions.front();
      if (clip.audio.size() == 0) item.request.gamma = config.text_gamma;
      if (clip.audio.size() > 0) {
        item.request.audio = clip.audio.topRows(frames);
        item.onsets = onsets_from_audio_features(item.request.audio, kModelFps);
      }
      if (item.request.text.empty() && item.request.audio.size() == 0) continue;   // nothing to condition on
      item.features = to_double(clip.motion.topRows(frames));
      item.positions = decode_positions(skeleton, item.features);
      if (item.action == "speech") speech_only.push_back(items.size());
      items.push_back(std::move(item));
    }
  }
  return items;
}

// Held-out phrasings: the first prompts_per_action prompts of every action the classifier knows, at
// text_gamma. seen_verbatim gets those a training caption already says (they are not held out).
std::vector<std::pair<std::string, ClipRequest>> held_out_phrasings(const Prompts& prompts, const TrainingDataset& train,
                                                                    const ActionClassifier* classifier, const EvalConfig& config,
                                                                    std::vector<std::string>& seen_verbatim) {
  std::set<std::string> training_captions;
  for (const DatasetClip& clip : train.clips)
    for (const auto& c : clip.captions) training_captions.insert(normalize_text(c));
  std::vector<std::pair<std::string, ClipRequest>> phrasings;   // action, request
  const int phrasing_frames = std::min(config.max_frames, 80);
  for (const auto& [action, list] : prompts) {
    if (!known(classifier, action)) continue;
    for (int k = 0; k < std::min<int>(config.prompts_per_action, int(list.size())); ++k) {
      if (training_captions.count(normalize_text(list[size_t(k)]))) seen_verbatim.push_back(list[size_t(k)]);
      ClipRequest r;
      r.text = list[size_t(k)];
      r.frames = phrasing_frames;
      r.gamma = config.text_gamma;
      r.seed = mix_seed(config.seed ^ 0x5eedULL, phrasings.size());
      phrasings.emplace_back(action, r);
    }
  }
  return phrasings;
}

// The γ sweep's requests: the first sweep_clips speech-only items, each prompted with a sweep action's
// first prompt at every γ.
void plan_gamma_sweep(const Prompts& prompts, const std::vector<size_t>& speech_only, const EvalConfig& config, EvalPlan& plan) {
  for (const std::string& action : config.sweep_actions) {
    const auto found = prompts.find(action);
    if (found == prompts.end() || !known(plan.classifier, action) || !known(plan.classifier, "speech")) continue;
    for (int c = 0; c < std::min<int>(config.sweep_clips, int(speech_only.size())); ++c)
      for (double g : config.gammas) {
        const HeldOutItem& item = plan.items[speech_only[size_t(c)]];
        ClipRequest r = item.request;
        r.text = found->second.front();
        r.gamma = g;
        r.seed = mix_seed(config.seed ^ 0x9a33aULL, size_t(c));   // the same noise at every γ: only γ changes
        plan.sweep.push_back({action, g, speech_only[size_t(c)]});
        plan.sweep_requests.push_back(std::move(r));
      }
  }
}

// The seams' timeline: seam_segments text segments of seam_seconds, each an action's first prompt
// (the actions the classifier knows, or all without one).
Timeline seam_timeline(const Prompts& prompts, const ActionClassifier* classifier, const EvalConfig& config) {
  Timeline timeline;
  timeline.fps = kModelFps;
  timeline.seed = config.seed;
  timeline.source = "eval seams";
  std::vector<std::string> order;
  for (const auto& [action, list] : prompts)
    if (known(classifier, action) || !classifier) order.push_back(list.front());
  for (int s = 0; s < config.seam_segments && !order.empty(); ++s) {
    TimelineSegment seg;
    seg.index = s;
    seg.start = s * config.seam_seconds;
    seg.end = (s + 1) * config.seam_seconds;
    seg.text = order[size_t(s * 7) % order.size()];   // stride 7 over the sorted actions: varied neighbours
    seg.gamma = config.text_gamma;
    timeline.segments.push_back(seg);
  }
  return timeline;
}

// The report's head: what was run on, the classifier, the phrasings, and the ground truth's own
// metrics for reference.
json report_head(const EvalConfig& config, const EvalPlan& plan, const std::string& prompts_path,
                 const std::vector<std::string>& seen_verbatim) {
  std::vector<Matrix> gt_positions, gt_features;
  for (const auto& item : plan.items) gt_positions.push_back(item.positions), gt_features.push_back(item.features);
  const ActionClassifier* classifier = plan.classifier;
  json out = {{"format", "freetalker-eval"},
              {"version", 1},
              {"data", config.data_dir},
              {"split", config.split},
              {"seed", config.seed},
              {"text_gamma", config.text_gamma},
              {"held_out_clips", plan.items.size()},
              {"classifier", classifier ? json{{"classes", classifier->classes()}, {"training_accuracy", classifier->training_accuracy()},
                                               {"clips_per_class", config.classifier_clips_per_class}}
                                        : json(nullptr)},
              {"phrasings", {{"file", prompts_path}, {"prompts", plan.phrasings.size()}, {"seen_in_training_captions", seen_verbatim}}},
              {"ground_truth", set_metrics(gt_positions, gt_features, plan, plan.all)}};
  json per_source = json::object();
  for (const auto& [source, which] : plan.items_of_source) per_source[source] = which.size();
  out["held_out_sources"] = per_source;
  return out;
}

}  // namespace

void EvalConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) { throw Error("eval: '" + field + "' " + why); };
  if (data_dir.empty()) bad("data_dir", "is required (a dataset folder with dataset.json)");
  if (split != "train" && split != "val" && split != "test") bad("split", "must be train, val or test");
  if (clips_per_source < 0) bad("clips_per_source", "must be ≥ 0 (0 = all)");
  if (frame_quantum < 1) bad("frame_quantum", "must be ≥ 1");
  if (max_frames < std::max(frame_quantum, 20)) bad("max_frames", "must be ≥ 20 and ≥ frame_quantum");
  if (prompts_per_action < 1) bad("prompts_per_action", "must be ≥ 1");
  for (double g : gammas)
    if (!(g >= 0 && g <= 10)) bad("gammas", "must be in [0, 10]");
  if (!(text_gamma >= 0 && text_gamma <= 10)) bad("text_gamma", "must be in [0, 10]");
  if (sweep_clips < 0) bad("sweep_clips", "must be ≥ 0");
  if (seam_segments < 0 || seam_segments == 1) bad("seam_segments", "must be 0 (off) or ≥ 2");
  if (!(seam_seconds >= 2.0)) bad("seam_seconds", "must be ≥ 2 s");
  if (classifier_clips_per_class < 2) bad("classifier_clips_per_class", "must be ≥ 2");
}

std::vector<double> onsets_from_audio_features(const MatrixF& audio, double fps) {
  std::vector<double> out;
  if (audio.cols() <= kAudioOnset) return out;
  for (Eigen::Index r = 0; r < audio.rows(); ++r)
    if (audio(r, kAudioOnset) > 0.5f) out.push_back(double(r) / fps);
  return out;
}

json evaluate(const EvalConfig& config, const std::vector<EvalSubject>& subjects,
              const std::function<void(const EvalProgress&)>& progress, const std::atomic<bool>* cancel) {
  config.validate();
  if (progress) progress({"loading", 0.0});
  return evaluate(config, TrainingDataset::load(config.data_dir, "train"), subjects, progress, cancel);
}

json evaluate(const EvalConfig& config, const TrainingDataset& train, const std::vector<EvalSubject>& subjects,
              const std::function<void(const EvalProgress&)>& progress, const std::atomic<bool>* cancel) {
  config.validate();
  if (subjects.empty()) throw Error("eval: no subjects to evaluate");
  const auto report = [&](const std::string& stage, double fraction) {
    if (progress) progress({stage, fraction});
    if (cancel && cancel->load()) throw Cancelled();
  };
  report("loading", 0.0);
  const Skeleton skeleton = Skeleton::smplx_neutral();
  const TrainingDataset held = TrainingDataset::load(config.data_dir, config.split);
  const Labels labels = load_labels(config.data_dir);
  const std::string prompts_path = config.prompts_file.empty()
      ? (std::filesystem::path(assets_dir()) / "eval" / "heldout_prompts.json").string() : config.prompts_file;
  const Prompts prompts = load_prompts(prompts_path);
  EvalPlan plan;
  plan.mean.resize(Eigen::Index(train.mean.size()));
  plan.std.resize(Eigen::Index(train.std.size()));
  for (size_t d = 0; d < train.mean.size(); ++d) plan.mean(Eigen::Index(d)) = train.mean[d], plan.std(Eigen::Index(d)) = train.std[d];

  // ---- The plan, the same for every subject: classifier, held-out items, phrasings, γ sweep, seams.
  report("classifier", 0.02);
  const std::optional<ActionClassifier> trained = train_classifier(train, labels, skeleton, config);
  plan.classifier = trained ? &*trained : nullptr;
  std::vector<size_t> speech_only;
  plan.items = held_out_items(held, labels, skeleton, config, speech_only);
  if (plan.items.size() < 2) throw Error(config.data_dir + ": the '" + config.split + "' split has fewer than 2 usable clips");
  std::vector<std::string> seen_verbatim;
  plan.phrasings = held_out_phrasings(prompts, train, plan.classifier, config, seen_verbatim);
  plan_gamma_sweep(prompts, speech_only, config, plan);
  plan.seam_timeline = seam_timeline(prompts, plan.classifier, config);
  plan.all.resize(plan.items.size());
  std::iota(plan.all.begin(), plan.all.end(), size_t(0));
  for (size_t i = 0; i < plan.items.size(); ++i) plan.items_of_source[plan.items[i].source].push_back(i);
  json out = report_head(config, plan, prompts_path, seen_verbatim);

  // ---- Every subject on the plan.
  json results = json::object();
  const double per_subject = 0.9 / double(subjects.size());
  for (size_t s = 0; s < subjects.size(); ++s) {
    const EvalSubject& subject = subjects[s];
    const double base = 0.08 + per_subject * double(s);
    json r = json::object();
    report(subject.name + ": held-out clips", base);
    score_held_out(subject, skeleton, plan, r);
    report(subject.name + ": held-out phrasings", base + 0.4 * per_subject);
    if (!plan.phrasings.empty()) r["phrasings"] = score_phrasings(subject, skeleton, plan);
    if (!plan.sweep.empty()) {
      report(subject.name + ": gamma sweep", base + 0.6 * per_subject);
      r["gamma_sweep"] = score_gamma_sweep(subject, skeleton, plan, config);
    }
    if (subject.generate_timeline && plan.seam_timeline.segments.size() >= 2) {
      report(subject.name + ": seams", base + 0.8 * per_subject);
      r["seams"] = score_seams(subject, plan.seam_timeline);
    }
    results[subject.name] = r;
  }
  out["subjects"] = results;
  report("done", 1.0);
  return out;
}

}  // namespace ft
