// evaluate(): held-out items → every subject → SPEC §15 metrics as JSON (evaluation.h).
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

#include "freetalker/eval/action_classifier.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/eval/motion_metrics.h"
#include "freetalker/base/seeds.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/conditions/text_tokenizer.h"
#include "base/json_checks.h"

namespace ft {
namespace {

using nlohmann::json;
constexpr double kFps = 20.0;

struct HeldOutItem {
  std::string id, source, action;  // action "" when labels.json does not name one
  ClipRequest request;             // what every subject is asked to generate
  Matrix features, positions;      // the ground truth, cropped to request.frames
  std::vector<double> onsets;      // speech onsets (seconds), empty without speech
};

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
    if (!c.contains("id") || !c.contains("actions")) throw Error(path.string() + ": every clip needs 'id' and 'actions'");
    std::vector<std::string> actions = c["actions"].get<std::vector<std::string>>();
    std::string label;
    for (const auto& a : actions) label += (label.empty() ? "" : "+") + a;
    labels.action[c["id"].get<std::string>()] = label;
  }
  return labels;
}

std::map<std::string, std::vector<std::string>> load_prompts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the held-out prompts file");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  json_checks::reject_unknown_keys(j, {"format", "version", "description", "prompts"}, path);
  if (j.value("format", "") != "freetalker-eval-prompts") throw Error(path + ": 'format' must be \"freetalker-eval-prompts\"");
  if (!j.contains("prompts") || !j["prompts"].is_object()) throw Error(path + ": needs a 'prompts' object (action → sentences)");
  std::map<std::string, std::vector<std::string>> prompts;
  for (const auto& [action, list] : j["prompts"].items()) {
    if (!list.is_array() || list.empty()) throw Error(path + ": prompts of '" + action + "' must be a non-empty array of strings");
    prompts[action] = list.get<std::vector<std::string>>();
  }
  return prompts;
}

Matrix to_double(const MatrixF& m) { return m.cast<double>(); }

// A coarser reading of the classifier for models that get the kind of action but not its side or
// count: locomotion, arm gesture, head movement, standing, speaking.
std::string action_family(const std::string& action) {
  static const std::map<std::string, std::string> families = {
      {"walk_forward", "locomotion"}, {"walk_backward", "locomotion"}, {"walk_left", "locomotion"},
      {"walk_right", "locomotion"}, {"walk_circle", "locomotion"}, {"turn_left", "locomotion"},
      {"turn_right", "locomotion"}, {"turn_around", "locomotion"}, {"step_aside_left", "locomotion"},
      {"step_aside_right", "locomotion"}, {"nod", "head"}, {"shake_head", "head"}, {"look_around", "head"},
      {"idle", "idle"}, {"speech", "speech"}};
  const auto it = families.find(action);
  return it == families.end() ? "arms" : it->second;   // waves, points, raises, clap, bow, shrug, hips, arms crossed
}

// What the rig shows: forward kinematics of the decoded rotations and root (as generate() poses its
// output), not the ric channels' own positions, which a generated row need not keep consistent.
Matrix decode_positions(const Skeleton& skeleton, const Matrix& features) {
  return forward_kinematics(skeleton, decode_features(skeleton, features, kFps).clip);
}

int quantized_frames(int rows, const EvalConfig& config) {
  const int frames = std::min(rows, config.max_frames);
  return frames - frames % config.frame_quantum;
}

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

// The metrics of the motions generated for items[which[k]] (positions[which[k]], features[which[k]])
// against those items' ground truth.
json set_metrics(const std::vector<Matrix>& positions, const std::vector<Matrix>& features,
                 const std::vector<HeldOutItem>& items, const std::vector<size_t>& which,
                 const ActionClassifier* classifier, const Eigen::VectorXd& mean, const Eigen::VectorXd& std) {
  std::vector<Matrix> generated, reference;
  for (size_t i : which) generated.push_back(positions[i]), reference.push_back(items[i].positions);
  const SmoothnessReport gen = measure_smoothness(generated, kFps), gt = measure_smoothness(reference, kFps);
  const SmoothnessRatio ratio = smoothness_ratio(gen, gt);
  const Matrix kin_gt = kinetic_features(reference, kFps), kin_gen = kinetic_features(generated, kFps);
  const FeatureScale scale = fit_feature_scale(kin_gt);
  std::vector<double> skating, ssim, beat, beat_gt;
  int labelled = 0, right = 0;
  for (size_t i : which) {
    skating.push_back(measure_foot_skating(positions[i], kFps).skating_fraction);
    if (!items[i].onsets.empty()) {
      beat.push_back(beat_consistency(positions[i], kFps, items[i].onsets).score);
      beat_gt.push_back(beat_consistency(items[i].positions, kFps, items[i].onsets).score);
    }
    if (items[i].request.audio.size() == 0 && items[i].features.rows() >= 11)
      ssim.push_back(feature_ssim(features[i], items[i].features, mean, std));
    if (classifier && !items[i].action.empty() && classifier->class_index(items[i].action) >= 0) {
      ++labelled;
      right += classifier->predict(positions[i]) == items[i].action;
    }
  }
  json out = {{"clips", which.size()},
              {"acceleration", {{"mean", gen.acceleration.mean}, {"ground_truth", gt.acceleration.mean}, {"ratio", ratio.acceleration}}},
              {"jerk", {{"mean", gen.jerk.mean}, {"ground_truth", gt.jerk.mean}, {"ratio", ratio.jerk}}},
              {"frechet_kinetic", frechet_distance(kin_gt, kin_gen)},
              {"diversity", diversity(apply_feature_scale(kin_gen, scale))},
              {"diversity_ground_truth", diversity(apply_feature_scale(kin_gt, scale))},
              {"foot_skating", mean_of(skating)}};
  if (!beat.empty()) out["beat_consistency"] = {{"mean", mean_of(beat)}, {"ground_truth", mean_of(beat_gt)}, {"clips", beat.size()}};
  if (!ssim.empty()) out["ssim"] = {{"mean", mean_of(ssim)}, {"clips", ssim.size()}};
  if (labelled > 0) out["action_accuracy"] = {{"accuracy", double(right) / labelled}, {"clips", labelled}};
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
  const auto prompts = load_prompts(prompts_path);
  Eigen::VectorXd mean(train.mean.size()), std(train.std.size());
  for (size_t d = 0; d < train.mean.size(); ++d) mean(Eigen::Index(d)) = train.mean[d], std(Eigen::Index(d)) = train.std[d];
  const auto label_of = [&](const std::string& id) {
    const auto it = labels.action.find(id);
    return it == labels.action.end() ? std::string() : it->second;
  };

  // ---- The classifier, on the train split's labelled clips (capped per class, first ones by index).
  report("classifier", 0.02);
  std::map<std::string, int> taken;
  std::vector<Matrix> classifier_clips;
  std::vector<std::string> classifier_labels;
  for (const DatasetClip& clip : train.clips) {
    const std::string label = label_of(clip.id);
    if (label.empty() || label.find('+') != std::string::npos) continue;   // single-action clips only
    const int frames = quantized_frames(int(clip.motion.rows()), config);
    if (frames < config.frame_quantum || taken[label] >= config.classifier_clips_per_class) continue;
    ++taken[label];
    classifier_clips.push_back(decode_positions(skeleton, to_double(clip.motion.topRows(frames))));
    classifier_labels.push_back(label);
  }
  // Without labels (a converted real corpus) the classifier's stages are skipped; the rest still runs.
  std::optional<ActionClassifier> trained;
  if (taken.size() >= 2) trained = ActionClassifier::train(classifier_clips, classifier_labels, kFps);
  classifier_clips.clear();
  const ActionClassifier* classifier = trained ? &*trained : nullptr;
  const auto known = [&](const std::string& label) { return classifier && classifier->class_index(label) >= 0; };

  // ---- Held-out items: per source, clips shuffled by the seed, the first clips_per_source.
  std::map<std::string, std::vector<size_t>> by_source;
  for (size_t i = 0; i < held.clips.size(); ++i)
    if (quantized_frames(int(held.clips[i].motion.rows()), config) >= config.frame_quantum) by_source[held.clips[i].source].push_back(i);
  std::vector<HeldOutItem> items;
  std::vector<size_t> speech_only;   // items with speech and no other action (the γ sweep's clips)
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
      item.action = label_of(clip.id);
      const int frames = quantized_frames(int(clip.motion.rows()), config);
      item.request.frames = frames;
      item.request.seed = mix_seed(config.seed, items.size());
      if (!clip.captions.empty()) item.request.text = clip.captions.front();
      if (clip.audio.size() == 0) item.request.gamma = config.text_gamma;
      if (clip.audio.size() > 0) {
        item.request.audio = clip.audio.topRows(frames);
        item.onsets = onsets_from_audio_features(item.request.audio, kFps);
      }
      if (item.request.text.empty() && item.request.audio.size() == 0) continue;   // nothing to condition on
      item.features = to_double(clip.motion.topRows(frames));
      item.positions = decode_positions(skeleton, item.features);
      if (item.action == "speech") speech_only.push_back(items.size());
      items.push_back(std::move(item));
    }
  }
  if (items.size() < 2) throw Error(config.data_dir + ": the '" + config.split + "' split has fewer than 2 usable clips");

  // ---- Held-out phrasings and the γ sweep's requests (the same for every subject).
  std::set<std::string> training_captions;
  for (const DatasetClip& clip : train.clips)
    for (const auto& c : clip.captions) training_captions.insert(normalize_text(c));
  std::vector<std::string> seen_verbatim;
  std::vector<std::pair<std::string, ClipRequest>> phrasings;   // action, request
  const int phrasing_frames = std::min(config.max_frames, 80);
  for (const auto& [action, list] : prompts) {
    if (!known(action)) continue;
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
  struct SweepItem {
    std::string action;
    double gamma;
    size_t item;
  };
  std::vector<SweepItem> sweep;
  std::vector<ClipRequest> sweep_requests;
  for (const std::string& action : config.sweep_actions) {
    const auto found = prompts.find(action);
    if (found == prompts.end() || !known(action) || !known("speech")) continue;
    for (int c = 0; c < std::min<int>(config.sweep_clips, int(speech_only.size())); ++c)
      for (double g : config.gammas) {
        const HeldOutItem& item = items[speech_only[size_t(c)]];
        ClipRequest r = item.request;
        r.text = found->second.front();
        r.gamma = g;
        r.seed = mix_seed(config.seed ^ 0x9a33aULL, size_t(c));   // the same noise at every γ: only γ changes
        sweep.push_back({action, g, speech_only[size_t(c)]});
        sweep_requests.push_back(std::move(r));
      }
  }
  Timeline seam_timeline;
  seam_timeline.fps = kFps;
  seam_timeline.seed = config.seed;
  seam_timeline.source = "eval seams";
  {
    std::vector<std::string> order;
    for (const auto& [action, list] : prompts)
      if (known(action) || !classifier) order.push_back(list.front());
    for (int s = 0; s < config.seam_segments && !order.empty(); ++s) {
      TimelineSegment seg;
      seg.index = s;
      seg.start = s * config.seam_seconds;
      seg.end = (s + 1) * config.seam_seconds;
      seg.text = order[size_t(s * 7) % order.size()];   // stride 7 over the sorted actions: varied neighbours
      seg.gamma = config.text_gamma;
      seam_timeline.segments.push_back(seg);
    }
  }

  // ---- Ground truth, for reference.
  std::vector<size_t> all(items.size());
  std::iota(all.begin(), all.end(), size_t(0));
  std::map<std::string, std::vector<size_t>> items_of_source;
  for (size_t i = 0; i < items.size(); ++i) items_of_source[items[i].source].push_back(i);
  std::vector<Matrix> gt_positions, gt_features;
  for (const auto& item : items) gt_positions.push_back(item.positions), gt_features.push_back(item.features);
  json out = {{"format", "freetalker-eval"},
              {"version", 1},
              {"data", config.data_dir},
              {"split", config.split},
              {"seed", config.seed},
              {"text_gamma", config.text_gamma},
              {"held_out_clips", items.size()},
              {"classifier", classifier ? json{{"classes", classifier->classes()}, {"training_accuracy", classifier->training_accuracy()},
                                               {"clips_per_class", config.classifier_clips_per_class}}
                                        : json(nullptr)},
              {"phrasings", {{"file", prompts_path}, {"prompts", phrasings.size()}, {"seen_in_training_captions", seen_verbatim}}},
              {"ground_truth", set_metrics(gt_positions, gt_features, items, all, classifier, mean, std)}};
  json per_source = json::object();
  for (const auto& [source, which] : items_of_source) per_source[source] = which.size();
  out["held_out_sources"] = per_source;

  json results = json::object();
  const double per_subject = 0.9 / double(subjects.size());
  for (size_t s = 0; s < subjects.size(); ++s) {
    const EvalSubject& subject = subjects[s];
    const double base = 0.08 + per_subject * double(s);
    json r = json::object();
    // Held-out clips.
    report(subject.name + ": held-out clips", base);
    std::vector<ClipRequest> requests;
    for (const auto& item : items) requests.push_back(item.request);
    const std::vector<Matrix> features = subject.sample(requests);
    if (features.size() != requests.size()) throw Error("eval: subject '" + subject.name + "' returned the wrong number of clips");
    std::vector<Matrix> positions;
    for (size_t i = 0; i < features.size(); ++i) {
      if (features[i].rows() != requests[i].frames || features[i].cols() != 659)
        throw Error("eval: subject '" + subject.name + "' returned a clip of the wrong shape");
      positions.push_back(decode_positions(skeleton, features[i]));
    }
    r["held_out"] = set_metrics(positions, features, items, all, classifier, mean, std);
    json by_source = json::object();   // text and speech clips behave differently: keep them apart too
    for (const auto& [source, which] : items_of_source)
      if (which.size() >= 2) by_source[source] = set_metrics(positions, features, items, which, classifier, mean, std);
    r["held_out_by_source"] = by_source;

    // Held-out phrasings.
    report(subject.name + ": held-out phrasings", base + 0.4 * per_subject);
    std::vector<ClipRequest> phrasing_requests;
    for (const auto& p : phrasings) phrasing_requests.push_back(p.second);
    const std::vector<Matrix> phrased = phrasings.empty() ? std::vector<Matrix>() : subject.sample(phrasing_requests);
    json per_action = json::object();
    int right = 0, same_family = 0;
    for (size_t i = 0; i < phrasings.size(); ++i) {
      const std::string guess = classifier->predict(decode_positions(skeleton, phrased[i]));
      const bool ok = guess == phrasings[i].first;
      right += ok;
      same_family += action_family(guess) == action_family(phrasings[i].first);
      json& a = per_action[phrasings[i].first];
      if (a.is_null()) a = {{"prompts", 0}, {"correct", 0}, {"predicted", json::array()}};
      a["prompts"] = a["prompts"].get<int>() + 1;
      a["correct"] = a["correct"].get<int>() + int(ok);
      a["predicted"].push_back(guess);
    }
    if (!phrasings.empty())
      r["phrasings"] = {{"accuracy", double(right) / double(phrasings.size())},
                        {"family_accuracy", double(same_family) / double(phrasings.size())},
                        {"per_action", per_action}};

    // γ sweep.
    if (!sweep.empty()) {
      report(subject.name + ": gamma sweep", base + 0.6 * per_subject);
      const std::vector<Matrix> swept = subject.sample(sweep_requests);
      json curve = json::array();
      for (double g : config.gammas) {
        std::vector<double> p_action, p_speech, beat, hit;
        for (size_t i = 0; i < sweep.size(); ++i) {
          if (sweep[i].gamma != g) continue;
          const Matrix pos = decode_positions(skeleton, swept[i]);
          const Eigen::VectorXd p = classifier->probabilities(pos);
          p_action.push_back(p(classifier->class_index(sweep[i].action)));
          p_speech.push_back(p(classifier->class_index("speech")));
          hit.push_back(classifier->classes()[size_t(std::max_element(p.data(), p.data() + p.size()) - p.data())] == sweep[i].action);
          beat.push_back(beat_consistency(pos, kFps, items[sweep[i].item].onsets).score);
        }
        curve.push_back({{"gamma", g}, {"p_action", mean_of(p_action)}, {"p_speech", mean_of(p_speech)},
                         {"action_accuracy", mean_of(hit)}, {"beat_consistency", mean_of(beat)}, {"clips", p_action.size()}});
      }
      r["gamma_sweep"] = {{"actions", config.sweep_actions}, {"curve", curve}};
    }

    // Seams.
    if (subject.generate_timeline && seam_timeline.segments.size() >= 2) {
      report(subject.name + ": seams", base + 0.8 * per_subject);
      const GeneratedMotion joined = subject.generate_timeline(seam_timeline, true);
      const GeneratedMotion naive = subject.generate_timeline(seam_timeline, false);
      const SeamReport a = measure_seams(joined.positions, joined.fps, joined.transitions);
      const SeamReport b = measure_seams(naive.positions, naive.fps, naive.transitions);
      r["seams"] = {{"transitions", a.ratios.size()}, {"mean", a.mean_ratio}, {"worst", a.worst_ratio},
                    {"naive_mean", b.mean_ratio}, {"naive_worst", b.worst_ratio}};
    }
    results[subject.name] = r;
  }
  out["subjects"] = results;
  report("done", 1.0);
  return out;
}

}  // namespace ft
