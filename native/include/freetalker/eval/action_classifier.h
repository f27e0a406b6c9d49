// A small action classifier for evaluation (DESIGN §15 "text-action accuracy"): does a generated motion
// perform the action its prompt asked for? Trained at evaluation time on the labelled corpus (the
// choreographer's labels.json), so it needs no stored weights and is the same in every run.
//
//   std::vector<ft::Matrix> clips = ...;          // joint positions, frames × 165, 20 fps, canonical start
//   std::vector<std::string> labels = ...;        // "wave_left", "walk_forward", "speech", ...
//   ft::ActionClassifier c = ft::ActionClassifier::train(clips, labels, 20.0);
//   std::string guess = c.predict(generated);     // the most probable label
//   Eigen::VectorXd p = c.probabilities(generated);   // over c.classes()
//
// Motion → a fixed-length descriptor (action_descriptor below) → multinomial logistic regression on
// standardised descriptors, class-balanced (the corpus has many more speech clips than any one action),
// L2-regularised, fitted by full-batch Adam from zero weights: deterministic, no random state.
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/types.h"

namespace ft {

// Per frame, in the body frame of that frame (pelvis at the origin, heading from the hips): 12 joints
// (head, neck, shoulders, elbows, wrists, knees, ankles) relative to the pelvis, the eyes' midpoint and
// left-to-right vector relative to the head (head pose), the wrists' distance; in the start frame: the
// pelvis ground travel, its height, the unwrapped heading change. Each of these 47 channels is summarised
// by mean, std, min, max, last − first, mean |Δ| per frame and its values at ¼, ½ and ¾ of the clip.
// positions: frames ≥ 4 × 165 (SMPL-X joints, Y up). Throws ft::Error otherwise.
Eigen::RowVectorXd action_descriptor(const Matrix& positions, double fps);

struct ActionClassifierConfig {
  int iterations = 400;
  double learning_rate = 0.05;   // Adam
  double l2 = 1e-3;              // on the weights (not the biases), per standardised feature
  void validate() const;         // throws ft::Error naming the bad field
};

class ActionClassifier {
 public:
  // clips and labels pair up; at least two distinct labels. Throws ft::Error naming the bad clip.
  static ActionClassifier train(const std::vector<Matrix>& clips, const std::vector<std::string>& labels, double fps,
                                const ActionClassifierConfig& config = {});

  const std::vector<std::string>& classes() const { return classes_; }   // sorted
  Eigen::VectorXd probabilities(const Matrix& positions) const;
  std::string predict(const Matrix& positions) const;
  // Index into classes() of a label, −1 when the classifier never saw it.
  int class_index(const std::string& label) const;
  double training_accuracy() const { return training_accuracy_; }

 private:
  double fps_ = 20;
  std::vector<std::string> classes_;
  Eigen::RowVectorXd mean_, scale_;
  Matrix weights_;            // descriptor dims × classes
  Eigen::RowVectorXd bias_;   // classes
  double training_accuracy_ = 0;
};

}  // namespace ft
