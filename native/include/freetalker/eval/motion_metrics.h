// Motion-quality metrics for evaluation (DESIGN §15), torch-free. `freetalker eval` calls these on joint
// positions (frames × 3J, metres, Y up, as ft::forward_kinematics returns) and on 659-d feature rows.
// Seam smoothness lives in seam_metrics.h (ft::measure_seams) and is not repeated here.
//
//   ft::Matrix gen = ft::forward_kinematics(skel, generated_clip);       // T × 165, at 20 fps
//   ft::Matrix gt = ft::forward_kinematics(skel, mocap_clip_at_20fps);
//
//   ft::SmoothnessReport s = ft::measure_smoothness(gen, 20.0);          // s.jerk.mean in m/s³
//   ft::SmoothnessRatio r = ft::smoothness_ratio(s, ft::measure_smoothness(gt, 20.0));  // 1 = like mocap
//
//   std::vector<ft::Matrix> gen_clips, gt_clips;                         // positions of many clips
//   ft::Matrix kin_gen = ft::kinetic_features(gen_clips, 20.0);          // clips × 165, one row per clip
//   ft::Matrix kin_gt = ft::kinetic_features(gt_clips, 20.0);
//   double fd = ft::frechet_distance(kin_gt, kin_gen);                   // reference first: it sets the scale
//   ft::FeatureScale scale = ft::fit_feature_scale(kin_gt);
//   double div = ft::diversity(ft::apply_feature_scale(kin_gen, scale)); // same units as the FD
//
//   ft::BeatReport b = ft::beat_consistency(gen, 20.0, ft::detect_onsets(audio.samples));
//   ft::BeatAlignment a = ft::beat_alignment(gen, 20.0, onsets);        // a.alignment: above chance
//   ft::FootSkatingReport f = ft::measure_foot_skating(gen, 20.0);
//   double ssim = ft::feature_ssim(gen_feats, gt_feats, model_mean, model_std);
//
// Every function throws ft::Error for bad input, naming the argument (positions, reference, mean, …) or
// the config field. Definitions and default thresholds are stated next to each function; docs/EVALUATION.md
// repeats them in one list.
#pragma once

#include <cstdint>
#include <vector>

#include "freetalker/base/types.h"

namespace ft {

// ---------------------------------------------------------------------------------------------------
// Jerk and acceleration. With h = 1/fps and p_t a joint's position at frame t:
//   acceleration a_t = (p_{t+1} − 2 p_t + p_{t−1}) / h²                 t = 1 … T−2      (m/s²)
//   jerk         j_t = (p_{t+2} − 3 p_{t+1} + 3 p_t − p_{t−1}) / h³      t = 1 … T−3      (m/s³)
// (the second central and third forward-shifted differences; both are exact for polynomials of their
// order, so x = a·t³ has jerk exactly 6a). The statistics are over every (frame, joint) sample of the
// magnitude |a_t| or |j_t|, pooled, with the population std. Mocap is the reference: a generated motion
// is better the closer its ratio to the ground truth is to 1 (over-smoothed < 1, jittery > 1).

struct MagnitudeStats {
  double mean = 0, std = 0;
  long samples = 0;   // (frame, joint) pairs pooled
};

struct SmoothnessReport {
  MagnitudeStats acceleration;  // m/s²
  MagnitudeStats jerk;          // m/s³
};

// positions: frames × 3J with at least 4 frames.
SmoothnessReport measure_smoothness(const Matrix& positions, double fps);
// Pooled over several clips (each ≥ 4 frames) at one rate; the differences never cross a clip boundary.
SmoothnessReport measure_smoothness(const std::vector<Matrix>& clips, double fps);

struct SmoothnessRatio {
  double acceleration = 0, jerk = 0;   // generated mean / reference mean
};
// Throws when the reference is motionless (a zero mean), naming 'reference'.
SmoothnessRatio smoothness_ratio(const SmoothnessReport& generated, const SmoothnessReport& reference);

// ---------------------------------------------------------------------------------------------------
// Kinetic features (our definition, after the "kinetic features" of AIST++/Bailando, Onuma et al. 2008).
// On world positions at rate fps, per joint j, with the central velocity v_t = (p_{t+1} − p_{t−1}) / 2h
// and the acceleration a_t above, both at t = 1 … T−2 (unit mass):
//   [3j]     horizontal kinetic energy  mean_t ½ (v_x² + v_z²)          m²/s²
//   [3j + 1] vertical kinetic energy    mean_t ½ v_y²                   m²/s²
//   [3j + 2] energy expenditure         mean_t |v_t| · |a_t|            m²/s³
// The third is the magnitude of the power per unit mass bounded from above, so a joint swinging along a
// curve (v ⟂ a) still spends energy. Means over time make clips of any length comparable. World
// positions keep the root's travel: a speaker who walks about has more kinetic energy than one who stands.

// One clip (frames ≥ 3) → a row of 3J values.
Eigen::RowVectorXd kinetic_features(const Matrix& positions, double fps);
// Several clips → clips × 3J (all clips must have the same joint count).
Matrix kinetic_features(const std::vector<Matrix>& clips, double fps);

// Per-dimension scale of a reference set of feature rows. The std is the sample std (N − 1), floored at
// relative_std_floor × the median std over dimensions (and at 1e-12): a dimension that barely varies in
// the reference (a joint locked to its parent) would otherwise turn any generated jitter into a huge
// distance and dominate the sum.
struct FeatureScale {
  Eigen::RowVectorXd mean, std;
};
FeatureScale fit_feature_scale(const Matrix& reference, double relative_std_floor = 0.01);
Matrix apply_feature_scale(const Matrix& features, const FeatureScale& scale);   // (x − mean) / std per column

// Fréchet distance between Gaussian fits of two sets of feature rows (clips × D each):
//   FD = |μ_r − μ_g|² + Tr(Σ_r + Σ_g − 2 (Σ_r Σ_g)^{1/2})
// after both sets are scaled by fit_feature_scale(reference) — so a set shifted by s has FD = Σ_d (s_d/σ_d)².
// Tr((Σ_r Σ_g)^{1/2}) = Σ_i √λ_i with λ_i the eigenvalues of the symmetric PSD matrix √Σ_r Σ_g √Σ_r, from
// self-adjoint eigen-decompositions with negative round-off eigenvalues clamped to 0 (no iteration, no
// complex roots). Both covariances (sample, N − 1) get `ridge` · I added, which keeps √Σ_r well defined
// when there are fewer clips than dimensions; it moves FD by O(ridge) only because it enters both sets.
struct FrechetConfig {
  double relative_std_floor = 0.01;  // see FeatureScale
  double ridge = 1e-6;               // in scaled units (the reference's variance is ~1 per dimension)
  void validate() const;             // throws ft::Error naming the bad field
};
// Each set needs ≥ 2 rows and the same column count.
double frechet_distance(const Matrix& reference, const Matrix& generated, const FrechetConfig& config = {});

// ---------------------------------------------------------------------------------------------------
// Diversity: mean Euclidean distance between feature rows of distinct clips. When the set has at most
// `pairs` distinct pairs, all of them are used (exact); otherwise `pairs` pairs (i ≠ j) are drawn with
// std::mt19937_64(seed), the index being draw mod N, so the number is reproducible on every platform.
// Pass rows already scaled (apply_feature_scale with the reference's scale) to compare sets.
struct DiversityConfig {
  int pairs = 1000;
  std::uint64_t seed = 0;
  void validate() const;
};
double diversity(const Matrix& features, const DiversityConfig& config = {});   // features: ≥ 2 rows

// ---------------------------------------------------------------------------------------------------
// Beat consistency (the beat-alignment score of Li et al. 2021, AIST++ "BeatAlign", from its definition).
// Motion speed s_t = mean over joints of |p_{t+1} − p_{t−1}| / 2h (central; one-sided at the ends),
// smoothed by a Gaussian of speed_smoothing_sigma frames (edges replicated). Motion beats are its strict
// local minima: s_t < s_{t−1} and s_t ≤ s_{t+1}, 0 < t < T−1 (a flat stretch counts once, at its start;
// a still clip has none). Score = mean over motion beats of exp(−d² / 2σ²), d = distance in frames from the
// beat to the nearest onset (onset seconds × fps, not rounded). σ = 3 frames by default, Li et al.'s
// value — at the 20 fps model rate that is 0.15 s, so compute at 20 fps to compare with our own numbers.
// Speech onsets are dense (aubio gives ~4 per second on BEAT2), so the chance level is high (~0.8 there):
// compare a model with the ground truth's score on the same audio, not with 0.
struct BeatConfig {
  double speed_smoothing_sigma = 1.0;  // frames; 0 = none
  double sigma = 3.0;                  // frames
  void validate() const;
};
struct BeatReport {
  double score = 0;                  // in [0, 1]; 0 when there are no motion beats or no onsets
  int motion_beats = 0, onsets = 0;  // so callers can skip clips that have none
  std::vector<int> beat_frames;      // the motion beats
};
BeatReport beat_consistency(const Matrix& positions, double fps, const std::vector<double>& onset_seconds,
                            const BeatConfig& config = {});

// Beat alignment: how much of beat_consistency is the motion's timing rather than the speech's onset
// density. Dense onsets score high by chance, and how high depends on the recording (0.33 to 0.84 over
// six files of unseen speech for the same real motion), so scores on different speech do not compare.
// Here the same motion's beats are scored again against the onsets shifted circularly by every whole
// frame from min_shift_seconds to T/fps − min_shift_seconds (an onset pushed past the end re-enters at
// the start: the density stays), and alignment = score − the mean of those shifted scores. Motion that
// ignores the speech scores ≈ 0 on any speech; motion whose beats sit on the onsets scores > 0.
struct BeatAlignment {
  double score = 0;       // beat_consistency on the onsets as they are
  double shifted = 0;     // its mean over the circular shifts
  double alignment = 0;   // score − shifted
  int shifts = 0;         // 0 when the motion is too short for any shift (alignment 0) or has no beats
};
BeatAlignment beat_alignment(const Matrix& positions, double fps, const std::vector<double>& onset_seconds,
                             double min_shift_seconds = 1.0, const BeatConfig& config = {});

// ---------------------------------------------------------------------------------------------------
// Foot skating. For each foot joint (SMPL-X left_ankle 7, right_ankle 8, left_foot 10, right_foot 11),
// its floor is the floor_percentile of its own heights (y) over the clip (linear interpolation between
// order statistics) — per joint, because an ankle rests higher than the ball of the foot. Over each step
// t → t+1 the joint is in contact when its height is below floor + contact_height at both frames, and it
// skates when in contact and its horizontal (x, z) displacement exceeds slide_speed · h. A step skates when
// any foot joint does. Defaults: 5th percentile, 2.5 cm, 0.5 m/s (= 2.5 cm per frame at 20 fps, the
// speed threshold of the GMD/HumanML3D skating ratio). The height is lower than their 5 cm because a
// speaker's shuffling steps keep the foot 3–5 cm up while it moves at ~1 m/s (BEAT2 2_scott_0_1_1: 10 % of
// steps would "skate" at 5 cm, 1 % at 2.5 cm), while feet at rest stay within ~2 cm of their floor.
struct FootSkatingConfig {
  std::vector<int> foot_joints = {7, 8, 10, 11};
  double floor_percentile = 5.0;   // in [0, 100]
  double contact_height = 0.025;   // m above the joint's floor
  double slide_speed = 0.5;        // m/s, horizontal
  void validate() const;
};
struct FootSkatingReport {
  double skating_fraction = 0;          // skating steps / (T − 1)
  double mean_skating_speed_mm = 0;     // mm per frame, mean horizontal displacement over skating (step, joint)
  double mean_contact_speed_mm = 0;     // mm per frame over all contact (step, joint) samples, unthresholded
  int steps = 0, skating_steps = 0;
};
// positions: frames ≥ 2, with every foot joint inside the joint count.
FootSkatingReport measure_foot_skating(const Matrix& positions, double fps, const FootSkatingConfig& config = {});

// ---------------------------------------------------------------------------------------------------
// SSIM between a generated and a ground-truth feature matrix (rows = frames, e.g. 659 columns), treated as
// images after per-column standardisation z = (x − mean) / std with the given mean/std (the model's
// normalisation). Standard SSIM (Wang et al. 2004): Gaussian window `window`×`window`, σ `window_sigma`,
// weights normalised to 1, local means/variances/covariance weighted (biased), C1 = (K1 L)², C2 = (K2 L)²
// with K1 = 0.01, K2 = 0.03 and dynamic range L = 8 (±4 std of standardised values); the mean of the SSIM
// map over the windows that fit entirely inside the matrix ("valid", no padding). Matrices of different
// lengths are cropped to the shorter one's first rows; both need ≥ `window` rows and columns after that.
// SSIM(x, x) = 1.
struct SsimConfig {
  int window = 11;            // odd, ≥ 3
  double window_sigma = 1.5;
  double dynamic_range = 8.0;
  double k1 = 0.01, k2 = 0.03;
  void validate() const;
};
double feature_ssim(const Matrix& generated, const Matrix& reference, const Eigen::VectorXd& mean,
                    const Eigen::VectorXd& std, const SsimConfig& config = {});

}  // namespace ft
