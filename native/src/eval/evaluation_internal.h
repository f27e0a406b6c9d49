// Internal to evaluate() (evaluation.h): the plan every subject is measured on, which evaluation.cc
// builds once, and the scoring of one subject's answers against it (evaluation_scoring.cc).
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/types.h"
#include "freetalker/eval/action_classifier.h"
#include "freetalker/eval/evaluation.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/timeline.h"

namespace ft::eval_internal {

struct HeldOutItem {
  std::string id, source, action;  // action "" when labels.json does not name one
  ClipRequest request;             // what every subject is asked to generate
  Matrix features, positions;      // the ground truth, cropped to request.frames
  std::vector<double> onsets;      // speech onsets (seconds), empty without speech
};

// One request of the γ sweep: a speech-only held-out item prompted with an action's text at one γ.
struct SweepItem {
  std::string action;
  double gamma;
  size_t item;  // in EvalPlan::items
};

// What every subject is asked, and what its answers are measured against: the same for all of them.
struct EvalPlan {
  const ActionClassifier* classifier = nullptr;  // null without action labels: its stages are skipped
  Eigen::VectorXd mean, std;                     // the train split's feature statistics (for SSIM)
  std::vector<HeldOutItem> items;
  std::vector<size_t> all;                                     // every item: 0, 1, …
  std::map<std::string, std::vector<size_t>> items_of_source;
  std::vector<std::pair<std::string, ClipRequest>> phrasings;  // action, request
  std::vector<SweepItem> sweep;
  std::vector<ClipRequest> sweep_requests;                     // one per sweep item
  Timeline seam_timeline;
};

// What the rig shows: forward kinematics of the decoded rotations and root (as generate() poses its
// output), not the ric channels' own positions, which a generated row need not keep consistent.
Matrix decode_positions(const Skeleton& skeleton, const Matrix& features);

// The metrics of the motions generated for plan.items[which[k]] (positions[which[k]],
// features[which[k]]) against those items' ground truth.
nlohmann::json set_metrics(const std::vector<Matrix>& positions, const std::vector<Matrix>& features, const EvalPlan& plan,
                           const std::vector<size_t>& which);

// One subject's parts of the report, each from the motions it asks the subject for.
// "held_out" (every item) and "held_out_by_source" (sources with ≥ 2 items) into r; throws ft::Error
// when the subject returns the wrong number of clips or a clip of the wrong shape.
void score_held_out(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan, nlohmann::json& r);
// "phrasings": how often the classifier reads each held-out phrasing's action back (plan.phrasings ≠ ∅).
nlohmann::json score_phrasings(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan);
// "gamma_sweep": per γ, the prompted action's and speech's probabilities and beat consistency (plan.sweep ≠ ∅).
nlohmann::json score_gamma_sweep(const EvalSubject& subject, const Skeleton& skeleton, const EvalPlan& plan,
                                 const EvalConfig& config);
// "seams": the timeline joined with and without handshakes (subject.generate_timeline set).
nlohmann::json score_seams(const EvalSubject& subject, const Timeline& timeline);

}  // namespace ft::eval_internal
