// evaluate()'s scoring of one subject: held-out clips, phrasings, γ sweep and seams (evaluation_internal.h).
#include <algorithm>
#include <map>

#include "eval/evaluation_internal.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/eval/motion_metrics.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"

namespace ft::eval_internal {
namespace {

using nlohmann::json;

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

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

}  // namespace

Matrix decode_positions(const Skeleton& skeleton, const Matrix& features) {
  return forward_kinematics(skeleton, decode_features(skeleton, features, kModelFps).clip);
}

json set_metrics(const std::vector<Matrix>& positions, const std::vector<Matrix>& features, const EvalPlan& plan,
                 const std::vector<size_t>& which) {
  const std::vector<HeldOutItem>& items = plan.items;
  const ActionClassifier* classifier = plan.classifier;
  std::vector<Matrix> generated, reference;
  for (size_t i : which) generated.push_back(positions[i]), reference.push_back(items[i].positions);
  const SmoothnessReport gen = measure_smoothness(generated, kModelFps), gt = measure_smoothness(reference, kModelFps);
  const SmoothnessRatio ratio = smoothness_ratio(gen, gt);
  const Matrix kin_gt = kinetic_features(reference, kModelFps), kin_gen = kinetic_features(generated, kModelFps);
  const FeatureScale scale = fit_feature_scale(kin_gt);
  std::vector<double> skating, ssim, beat, beat_gt;
  int labelled = 0, right = 0;
  for (size_t i : which) {
    skating.push_back(measure_foot_skating(positions[i], kModelFps).skating_fraction);
    if (!items[i].onsets.empty()) {
      beat.push_back(beat_consistency(positions[i], kModelFps, items[i].onsets).score);
      beat_gt.push_back(beat_consistency(items[i].positions, kModelFps, items[i].onsets).score);
    }
    if (items[i].request.audio.size() == 0 && items[i].features.rows() >= 11)
      ssim.push_back(feature_ssim(features[i], items[i].features, plan.mean, plan.std));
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

void score_held_out(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan, json& r) {
  std::vector<ClipRequest> requests;
  for (const auto& item : plan.items) requests.push_back(item.request);
  const std::vector<Matrix> features = subject.sample(requests);
  if (features.size() != requests.size()) throw Error("eval: subject '" + subject.name + "' returned the wrong number of clips");
  std::vector<Matrix> positions;
  for (size_t i = 0; i < features.size(); ++i) {
    if (features[i].rows() != requests[i].frames || features[i].cols() != 659)
      throw Error("eval: subject '" + subject.name + "' returned a clip of the wrong shape");
    positions.push_back(decode_positions(skeleton, features[i]));
  }
  r["held_out"] = set_metrics(positions, features, plan, plan.all);
  json by_source = json::object();   // text and speech clips behave differently: keep them apart too
  for (const auto& [source, which] : plan.items_of_source)
    if (which.size() >= 2) by_source[source] = set_metrics(positions, features, plan, which);
  r["held_out_by_source"] = by_source;
}

json score_phrasings(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan) {
  const auto& phrasings = plan.phrasings;
  std::vector<ClipRequest> requests;
  for (const auto& p : phrasings) requests.push_back(p.second);
  const std::vector<Matrix> phrased = subject.sample(requests);
  json per_action = json::object();
  int right = 0, same_family = 0;
  for (size_t i = 0; i < phrasings.size(); ++i) {
    const std::string guess = plan.classifier->predict(decode_positions(skeleton, phrased[i]));
    const bool ok = guess == phrasings[i].first;
    right += ok;
    same_family += action_family(guess) == action_family(phrasings[i].first);
    json& a = per_action[phrasings[i].first];
    if (a.is_null()) a = {{"prompts", 0}, {"correct", 0}, {"predicted", json::array()}};
    a["prompts"] = a["prompts"].get<int>() + 1;
    a["correct"] = a["correct"].get<int>() + int(ok);
    a["predicted"].push_back(guess);
  }
  return {{"accuracy", double(right) / double(phrasings.size())},
          {"family_accuracy", double(same_family) / double(phrasings.size())},
          {"per_action", per_action}};
}

json score_gamma_sweep(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan, const EvalConfig& config) {
  const auto& sweep = plan.sweep;
  const ActionClassifier* classifier = plan.classifier;
  const std::vector<Matrix> swept = subject.sample(plan.sweep_requests);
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
      beat.push_back(beat_consistency(pos, kModelFps, plan.items[sweep[i].item].onsets).score);
    }
    curve.push_back({{"gamma", g}, {"p_action", mean_of(p_action)}, {"p_speech", mean_of(p_speech)},
                     {"action_accuracy", mean_of(hit)}, {"beat_consistency", mean_of(beat)}, {"clips", p_action.size()}});
  }
  return {{"actions", config.sweep_actions}, {"curve", curve}};
}

json score_seams(const EvalSubject& subject, const Timeline& timeline) {
  const GeneratedMotion joined = subject.generate_timeline(timeline, true);
  const GeneratedMotion naive = subject.generate_timeline(timeline, false);
  const SeamReport a = measure_seams(joined.positions, joined.fps, joined.transitions);
  const SeamReport b = measure_seams(naive.positions, naive.fps, naive.transitions);
  return {{"transitions", a.ratios.size()}, {"mean", a.mean_ratio}, {"worst", a.worst_ratio},
          {"naive_mean", b.mean_ratio}, {"naive_worst", b.worst_ratio}};
}

}  // namespace ft::eval_internal
