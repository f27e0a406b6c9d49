// Seam smoothness (DESIGN §15): how much the hand-over between two generated clips stands out from the
// motion around it. Used by `freetalker bench seams`, the DoubleTake tests and evaluation.
//
//   ft::SeamReport r = ft::measure_seams(m.positions, m.fps, m.transitions);
//   r.ratios[i];   // transition i: its largest joint-velocity jump / the median jump away from seams
//   r.mean_ratio;  // 1 ≈ the seams look like any other frame; naive concatenation gives many times that
//
// The jump at frame f is the mean over joints of |p(f+1) − 2 p(f) + p(f−1)| (the change of each joint's
// velocity vector, metres per frame²): it sees a pose snap and a reversal alike, where a speed change
// would miss a direction flip. A transition's value is the largest jump within ±window_frames of it
// (the planner's seam is not one exact frame after resampling); the reference is the median jump over
// frames farther than exclusion_seconds from every transition.
#pragma once

#include <vector>

#include "freetalker/base/types.h"

namespace ft {

struct SeamConfig {
  int window_frames = 3;
  double exclusion_seconds = 0.5;
  // Gaussian low-pass (σ, seconds) on the positions first: 0 = none. Frame-to-frame jitter (an
  // under-trained model's) otherwise swamps the reference; a pose snap survives a short σ.
  double smoothing_seconds = 0.0;
  void validate() const;  // throws ft::Error naming the bad field
};

struct SeamReport {
  std::vector<double> ratios;   // one per transition
  double median_jump = 0;       // reference, metres per frame²
  double mean_ratio = 0, worst_ratio = 0;
};

// positions: frames × 3J; transitions in seconds. Throws ft::Error when there are too few frames away
// from the transitions to form a reference (fewer than 10).
SeamReport measure_seams(const Matrix& positions, double fps, const std::vector<double>& transitions,
                         const SeamConfig& config = {});

// Per-frame jump as above; frames 0 and T−1 get 0.
std::vector<double> joint_velocity_jumps(const Matrix& positions);

}  // namespace ft
