// Evaluation metrics (motion_metrics.h): analytic cases where the answer is known in closed form, error
// paths, and a sanity run on the real BEAT2 recording.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/eval/evaluation.h"
#include "freetalker/eval/motion_metrics.h"
#include "freetalker/eval/speech_realism.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "test_support.h"

namespace {

using ft_test::expect_error;

// frames × 3·joints positions with joint j at time t (seconds) given by `at`. The lambdas below spell out
// `-> ft::Vec3`: a deduced return type would be an Eigen expression referring to destroyed temporaries.
ft::Matrix trajectory(int frames, int joints, double fps, const std::function<ft::Vec3(double, int)>& at) {
  ft::Matrix p(frames, 3 * joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < joints; ++j) p.block<1, 3>(f, 3 * j) = at(f / fps, j).transpose();
  return p;
}

// ------------------------------------------------------------------------------------- smoothness

TEST(MotionMetrics, CubicMotionHasJerkSixA) {
  for (double fps : {20.0, 30.0}) {
    const double a = 0.7;
    const ft::Matrix p = trajectory(40, 1, fps, [&](double t, int) { return ft::Vec3(a * t * t * t, 1.0, 0.0); });
    const ft::SmoothnessReport s = ft::measure_smoothness(p, fps);
    EXPECT_NEAR(s.jerk.mean, 6 * a, 1e-6) << fps;
    EXPECT_NEAR(s.jerk.std, 0.0, 1e-6) << fps;
    EXPECT_EQ(s.jerk.samples, 40 - 3);
    // Acceleration 6·a·t, exact at t_k = k/fps for the central difference; mean over k = 1 … T−2.
    double expected = 0;
    for (int k = 1; k <= 38; ++k) expected += 6 * a * k / fps / 38.0;
    EXPECT_NEAR(s.acceleration.mean, expected, 1e-6) << fps;
    EXPECT_EQ(s.acceleration.samples, 40 - 2);
  }
}

TEST(MotionMetrics, ConstantVelocityHasNoAccelerationOrJerk) {
  const ft::Matrix p = trajectory(50, 55, 20.0, [](double t, int j) -> ft::Vec3 {
    return ft::Vec3(0.1 * j, 0.9, -0.2) + t * ft::Vec3(0.3 + 0.01 * j, -0.1, 0.5);
  });
  const ft::SmoothnessReport s = ft::measure_smoothness(p, 20.0);
  EXPECT_LT(s.acceleration.mean, 1e-9);
  EXPECT_LT(s.jerk.mean, 1e-9);
  EXPECT_EQ(s.acceleration.samples, 48 * 55);
}

TEST(MotionMetrics, PooledClipsNeverDifferenceAcrossTheirBoundary) {
  // Each clip moves at its own constant velocity: zero acceleration inside both, a kink if they were joined.
  const ft::Matrix slow = trajectory(30, 2, 20.0, [](double t, int) { return ft::Vec3(0.1 * t, 0, 0); });
  const ft::Matrix fast = trajectory(30, 2, 20.0, [](double t, int) { return ft::Vec3(5.0 - 2.0 * t, 0, 0); });
  const ft::SmoothnessReport s = ft::measure_smoothness(std::vector<ft::Matrix>{slow, fast}, 20.0);
  EXPECT_LT(s.acceleration.mean, 1e-9);
  EXPECT_EQ(s.jerk.samples, 2 * 2 * 27);
}

TEST(MotionMetrics, SmoothnessRatioToReference) {
  const auto wave = [](double amplitude) {
    return trajectory(60, 3, 20.0, [=](double t, int j) -> ft::Vec3 { return ft::Vec3(amplitude * std::sin(3 * t + j), 0, 0); });
  };
  const ft::SmoothnessRatio r = ft::smoothness_ratio(ft::measure_smoothness(wave(2.0), 20.0), ft::measure_smoothness(wave(1.0), 20.0));
  EXPECT_NEAR(r.acceleration, 2.0, 1e-9);
  EXPECT_NEAR(r.jerk, 2.0, 1e-9);
  const ft::Matrix still = ft::Matrix::Zero(10, 6);
  expect_error([&] { ft::smoothness_ratio(ft::measure_smoothness(wave(1.0), 20.0), ft::measure_smoothness(still, 20.0)); },
               "'reference'");
}

TEST(MotionMetrics, SmoothnessErrorsNameTheArgument) {
  expect_error([] { ft::measure_smoothness(ft::Matrix::Zero(10, 7), 20.0); }, "'positions' needs 3 columns");
  expect_error([] { ft::measure_smoothness(ft::Matrix::Zero(3, 6), 20.0); }, "'positions' has 3 frames");
  expect_error([] { ft::measure_smoothness(ft::Matrix::Zero(10, 6), 0.0); }, "'fps'");
  ft::Matrix bad = ft::Matrix::Zero(10, 6);
  bad(4, 2) = std::nan("");
  expect_error([&] { ft::measure_smoothness(std::vector<ft::Matrix>{ft::Matrix::Zero(10, 6), bad}, 20.0); },
               "'clips[1]' holds NaN");
}

// ------------------------------------------------------------------------------- kinetic features

TEST(MotionMetrics, KineticFeaturesOfKnownMotions) {
  // Joint 0 drifts at a constant velocity, joint 1 circles in the horizontal plane.
  const double r = 0.3, w = 2.0, fps = 20.0;
  const ft::Matrix p = trajectory(200, 2, fps, [&](double t, int j) -> ft::Vec3 {
    return j == 0 ? ft::Vec3(0.2 * t, -0.4 * t, 0.1 * t) : ft::Vec3(r * std::cos(w * t), 1.0, r * std::sin(w * t));
  });
  const Eigen::RowVectorXd k = ft::kinetic_features(p, fps);
  ASSERT_EQ(k.size(), 6);
  EXPECT_NEAR(k[0], 0.5 * (0.04 + 0.01), 1e-12);
  EXPECT_NEAR(k[1], 0.5 * 0.16, 1e-12);
  EXPECT_NEAR(k[2], 0.0, 1e-9);               // no acceleration, no expenditure
  EXPECT_NEAR(k[3], 0.5 * r * r * w * w, 1e-3);  // ½ (rω)²
  EXPECT_NEAR(k[4], 0.0, 1e-12);
  EXPECT_NEAR(k[5], r * r * w * w * w, 5e-3);    // |v|·|a| = rω · rω², constant although v ⟂ a

  const ft::Matrix rows = ft::kinetic_features(std::vector<ft::Matrix>{p, p.topRows(50)}, fps);
  EXPECT_EQ(rows.rows(), 2);
  EXPECT_NEAR(rows(1, 3), k[3], 1e-3);  // a time mean: clip length does not matter
  expect_error([&] { ft::kinetic_features(std::vector<ft::Matrix>{p, ft::Matrix::Zero(10, 9)}, fps); }, "'clips[1]'");
}

// ------------------------------------------------------------------------------ Fréchet distance

ft::Matrix correlated_set(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  ft::Matrix base(rows, cols), mix(cols, cols);
  for (int i = 0; i < rows; ++i)
    for (int c = 0; c < cols; ++c) base(i, c) = n(rng);
  for (int a = 0; a < cols; ++a)
    for (int b = 0; b < cols; ++b) mix(a, b) = (a == b ? 1.0 : 0.3 * n(rng));
  ft::Matrix out = base * mix;
  for (int c = 0; c < cols; ++c) out.col(c) *= std::pow(10.0, c % 3 - 1);  // mixed scales: 0.1, 1, 10
  return out;
}

TEST(MotionMetrics, FrechetOfASetWithItselfIsZero) {
  const ft::Matrix set = correlated_set(200, 8, 1);
  EXPECT_NEAR(ft::frechet_distance(set, set), 0.0, 1e-6);
  // Fewer clips than dimensions: singular covariance, still ≈ 0 and finite.
  const ft::Matrix few = correlated_set(3, 165, 2);
  const double fd = ft::frechet_distance(few, few);
  EXPECT_TRUE(std::isfinite(fd));
  EXPECT_NEAR(fd, 0.0, 1e-3);
}

TEST(MotionMetrics, FrechetOfAShiftedSetIsTheScaledShiftSquared) {
  const ft::Matrix set = correlated_set(200, 8, 3);
  const ft::FeatureScale scale = ft::fit_feature_scale(set);
  Eigen::RowVectorXd direction(8);
  direction << 1, -2, 0.5, 3, 0, 1, -1, 2;
  double previous = 0;
  for (double amount : {0.05, 0.2, 1.0, 3.0}) {
    const Eigen::RowVectorXd shift = amount * direction.cwiseProduct(scale.std);  // amount·direction in scaled units
    const ft::Matrix moved = set.rowwise() + shift;
    const double fd = ft::frechet_distance(set, moved);
    EXPECT_NEAR(fd, amount * amount * direction.squaredNorm(), 1e-6 * (1 + fd)) << amount;
    EXPECT_GT(fd, previous);
    previous = fd;
  }
}

TEST(MotionMetrics, FrechetCovarianceTermMatchesClosedForms) {
  // Spread ×2 about the mean: Σ_g = 4Σ_r, so Tr(Σ + 4Σ − 2·2Σ) = Tr(Σ_r) = D (unit variances after scaling).
  const ft::Matrix set = correlated_set(300, 6, 4);
  const Eigen::RowVectorXd mean = set.colwise().mean();
  const ft::Matrix wide = (2.0 * (set.rowwise() - mean)).rowwise() + mean;
  EXPECT_NEAR(ft::frechet_distance(set, wide), 6.0, 1e-4);
  // 1-D: (μ1 − μ2)² + (σ1 − σ2)² with σ_r = 1 after scaling.
  ft::Matrix a(4, 1), b(4, 1);
  a << -1, 1, -1, 1;          // mean 0, sample std 2/√3
  b << 2, 2.5, 2, 2.5;        // mean 2.25, sample std (1/√3)/2
  const double sa = 2 / std::sqrt(3.0), sb = 0.5 / std::sqrt(3.0);
  const double expected = std::pow(2.25 / sa, 2) + std::pow(1.0 - sb / sa, 2);
  EXPECT_NEAR(ft::frechet_distance(a, b), expected, 1e-5);
}

TEST(MotionMetrics, FrechetErrorsNameTheArgument) {
  const ft::Matrix set = correlated_set(10, 4, 5);
  expect_error([&] { ft::frechet_distance(set, ft::Matrix::Zero(10, 5)); }, "'generated' has 5 columns");
  expect_error([&] { ft::frechet_distance(set.topRows(1), set); }, "'reference' needs ≥ 2 rows");
  expect_error([&] { ft::frechet_distance(set, set.topRows(1)); }, "'generated' needs ≥ 2 rows");
  ft::FrechetConfig c;
  c.ridge = -1;
  expect_error([&] { ft::frechet_distance(set, set, c); }, "'ridge'");
}

// ------------------------------------------------------------------------------------- diversity

TEST(MotionMetrics, DiversityIsZeroForIdenticalClipsAndGrowsWithSpread) {
  EXPECT_EQ(ft::diversity(ft::Matrix::Constant(20, 5, 0.7)), 0.0);
  ft::Matrix two(2, 3);
  two << 0, 0, 0, 3, 4, 0;
  EXPECT_DOUBLE_EQ(ft::diversity(two), 5.0);
  const ft::Matrix set = correlated_set(100, 5, 6);  // 4950 pairs > 1000: sampled
  double previous = 0;
  for (double spread : {0.1, 1.0, 10.0}) {
    const double d = ft::diversity(spread * set);
    EXPECT_GT(d, previous);
    previous = d;
  }
  // Sampled is reproducible and close to the exact all-pairs mean.
  ft::DiversityConfig all;
  all.pairs = 5000;
  const double exact = ft::diversity(set, all), sampled = ft::diversity(set);
  EXPECT_EQ(sampled, ft::diversity(set));
  EXPECT_NEAR(sampled, exact, 0.05 * exact);
  ft::DiversityConfig other_seed;
  other_seed.seed = 9;
  EXPECT_NE(ft::diversity(set, other_seed), sampled);
  expect_error([] { ft::diversity(ft::Matrix::Zero(1, 3)); }, "'features' needs ≥ 2 rows");
  ft::DiversityConfig bad;
  bad.pairs = 0;
  expect_error([&] { ft::diversity(set, bad); }, "'pairs'");
}

// ------------------------------------------------------------------------------ beat consistency

// Every joint oscillates so that the mean speed ∝ |sin(π t / period)| has its minima at frames k·period.
ft::Matrix beating_motion(int frames, int period_frames, double fps) {
  return trajectory(frames, 55, fps, [&](double t, int j) -> ft::Vec3 {
    const double phase = M_PI * t * fps / period_frames;
    return ft::Vec3(0.01 * j, 1.0, 0.0) + (0.05 + 0.002 * j) * ft::Vec3(-std::cos(phase), 0.3 * -std::cos(phase), 0.0);
  });
}

TEST(MotionMetrics, BeatConsistencyIsHighOnBeatAndLowHalfABeatOff) {
  const double fps = 20.0;
  const int period = 20;  // frames (1 s)
  const ft::Matrix motion = beating_motion(400, period, fps);
  std::vector<double> on_beat, half_off, random;
  for (int k = 0; k * period < 400; ++k) {
    on_beat.push_back(k * period / fps);
    half_off.push_back((k * period + period / 2) / fps);
  }
  const ft::BeatReport aligned = ft::beat_consistency(motion, fps, on_beat);
  EXPECT_EQ(aligned.motion_beats, 19);  // interior minima at frames 20, 40, …, 380
  EXPECT_EQ(aligned.onsets, 20);
  EXPECT_GT(aligned.score, 0.99);
  const ft::BeatReport shifted = ft::beat_consistency(motion, fps, half_off);
  EXPECT_LT(shifted.score, 0.01);  // d = 10 frames: exp(−100/18)
  // Onsets at random times score in between (the chance level, ≈ 0.37 for σ = 3 and a 20-frame beat).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> when(0.0, 400 / fps);
  double chance = 0;
  for (int trial = 0; trial < 20; ++trial) {
    random.clear();
    for (size_t i = 0; i < on_beat.size(); ++i) random.push_back(when(rng));
    chance += ft::beat_consistency(motion, fps, random).score / 20.0;
  }
  EXPECT_GT(chance, 0.15);
  EXPECT_LT(chance, 0.65);
  // Still motion has no beats; no onsets gives no score. Both report zero rather than throwing.
  const ft::BeatReport still = ft::beat_consistency(ft::Matrix::Zero(50, 165), fps, on_beat);
  EXPECT_EQ(still.motion_beats, 0);
  EXPECT_EQ(still.score, 0.0);
  EXPECT_EQ(ft::beat_consistency(motion, fps, {}).score, 0.0);
  expect_error([&] { ft::beat_consistency(motion, fps, {0.5, std::nan("")}); }, "'onset_seconds[1]'");
  ft::BeatConfig bad;
  bad.sigma = 0;
  expect_error([&] { ft::beat_consistency(motion, fps, on_beat, bad); }, "'sigma'");
}

// Dense onsets score high by chance; beat alignment takes that level away. Beats on the onsets stand far
// above the same onsets shifted; dense random onsets score high on the raw score yet align at ≈ 0.
TEST(MotionMetrics, BeatAlignmentIsTheScoreAboveShiftedOnsetsAndNoneForUnrelatedOnsets) {
  const double fps = 20.0;
  const int period = 20;
  const ft::Matrix motion = beating_motion(400, period, fps);
  std::vector<double> on_beat, dense;
  for (int k = 0; k * period < 400; ++k) on_beat.push_back(k * period / fps);
  const ft::BeatAlignment aligned = ft::beat_alignment(motion, fps, on_beat);
  EXPECT_GT(aligned.score, 0.99);
  EXPECT_EQ(aligned.shifts, 400 - 2 * 20 + 1);   // every frame from 1 s to 19 s
  EXPECT_GT(aligned.shifted, 0.2);                // a circular shift moves the beat train off phase
  EXPECT_LT(aligned.shifted, 0.5);
  EXPECT_NEAR(aligned.alignment, aligned.score - aligned.shifted, 1e-12);

  std::mt19937 rng(5);
  std::uniform_real_distribution<double> when(0.0, 400 / fps);
  for (int i = 0; i < 80; ++i) dense.push_back(when(rng));   // 4 per second, as aubio finds in speech
  const ft::BeatAlignment unrelated = ft::beat_alignment(motion, fps, dense);
  EXPECT_GT(unrelated.score, 0.6);                 // the raw score calls this motion well on the beat
  EXPECT_LT(std::abs(unrelated.alignment), 0.06);  // it is not

  const ft::BeatAlignment too_short = ft::beat_alignment(motion.topRows(30), fps, on_beat);
  EXPECT_EQ(too_short.shifts, 0);
  EXPECT_EQ(too_short.alignment, 0.0);
  expect_error([&] { ft::beat_alignment(motion, fps, on_beat, 0.0); }, "'min_shift_seconds'");
  expect_error([&] { ft::beat_alignment(motion, fps, {0.5, std::nan("")}); }, "beat_alignment: 'onset_seconds[1]'");
}

// ---------------------------------------------------------------------------------- foot skating

// The neutral skeleton standing still, with its whole body moved by `root(t)` (seconds → metres).
ft::Matrix standing(int frames, double fps, const std::function<ft::Vec3(double)>& root) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(frames, 55, fps);
  for (int t = 0; t < frames; ++t) clip.translation.row(t) = root(t / fps).transpose();
  return ft::forward_kinematics(skel, clip);
}

TEST(MotionMetrics, FootJointIndicesAreTheSkeletons) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::FootSkatingConfig c;
  EXPECT_EQ(c.foot_joints, (std::vector<int>{skel.index_of("left_ankle"), skel.index_of("right_ankle"),
                                              skel.index_of("left_foot"), skel.index_of("right_foot")}));
}

TEST(MotionMetrics, PlantedFeetDoNotSkateSlidingFeetDo) {
  const double fps = 20.0;
  const ft::FootSkatingReport planted = ft::measure_foot_skating(standing(60, fps, [](double) { return ft::Vec3::Zero(); }), fps);
  EXPECT_EQ(planted.skating_fraction, 0.0);
  EXPECT_EQ(planted.skating_steps, 0);
  EXPECT_EQ(planted.mean_contact_speed_mm, 0.0);
  // The whole body glides at 1 m/s: every foot is on the floor and slides 50 mm per frame at 20 fps.
  const ft::FootSkatingReport gliding =
      ft::measure_foot_skating(standing(60, fps, [](double t) -> ft::Vec3 { return ft::Vec3(0.6 * t, 0, 0.8 * t); }), fps);
  EXPECT_EQ(gliding.skating_fraction, 1.0);
  EXPECT_NEAR(gliding.mean_skating_speed_mm, 50.0, 1e-9);
  // Slow creep (0.2 m/s = 10 mm/frame) is contact motion below the 0.5 m/s threshold.
  const ft::FootSkatingReport creeping =
      ft::measure_foot_skating(standing(60, fps, [](double t) -> ft::Vec3 { return ft::Vec3(0.2 * t, 0, 0); }), fps);
  EXPECT_EQ(creeping.skating_fraction, 0.0);
  EXPECT_NEAR(creeping.mean_contact_speed_mm, 10.0, 1e-9);
}

TEST(MotionMetrics, OnlyTheSlidingFootOnTheFloorCounts) {
  const double fps = 20.0;
  // Standing still for 20 frames, then the left foot joint slides on the floor for 20 steps, then it moves
  // just as fast 30 cm up in the air (a step, not skating).
  ft::Matrix p = standing(61, fps, [](double) { return ft::Vec3::Zero(); });
  for (int t = 20; t <= 60; ++t) {
    p(t, 3 * 10) += 0.05 * (t - 20);                 // 1 m/s
    if (t > 40) p(t, 3 * 10 + 1) += 0.3;
  }
  const ft::FootSkatingReport r = ft::measure_foot_skating(p, fps);
  EXPECT_EQ(r.steps, 60);
  EXPECT_EQ(r.skating_steps, 20);
  EXPECT_NEAR(r.skating_fraction, 20.0 / 60.0, 1e-12);
  EXPECT_NEAR(r.mean_skating_speed_mm, 50.0, 1e-9);
  expect_error([] { ft::measure_foot_skating(ft::Matrix::Zero(10, 30), 20.0); }, "outside 'positions'");
  ft::FootSkatingConfig bad;
  bad.contact_height = 0;
  expect_error([&] { ft::measure_foot_skating(p, fps, bad); }, "'contact_height'");
}

// ------------------------------------------------------------------------------------------- SSIM

// A smooth 659-column "feature matrix": waves along time and across columns, in per-column units.
ft::Matrix wave_features(int rows, const Eigen::VectorXd& mean, const Eigen::VectorXd& std) {
  ft::Matrix m(rows, 659);
  for (int t = 0; t < rows; ++t)
    for (int c = 0; c < 659; ++c) m(t, c) = mean[c] + std[c] * (std::sin(0.2 * t + 0.05 * c) + 0.5 * std::cos(0.03 * c * (1 + t % 7)));
  return m;
}

TEST(MotionMetrics, SsimIsOneForIdenticalAndFallsWithNoise) {
  Eigen::VectorXd mean(659), std(659);
  for (int c = 0; c < 659; ++c) {
    mean[c] = 0.1 * c;
    std[c] = 0.01 + 0.1 * (c % 5);
  }
  const ft::Matrix x = wave_features(60, mean, std);
  EXPECT_NEAR(ft::feature_ssim(x, x, mean, std), 1.0, 1e-12);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  ft::Matrix unit_noise(60, 659);
  for (int t = 0; t < 60; ++t)
    for (int c = 0; c < 659; ++c) unit_noise(t, c) = n(rng) * std[c];
  double previous = 1.0;
  for (double level : {0.05, 0.3, 1.0, 3.0}) {
    const double s = ft::feature_ssim(x + level * unit_noise, x, mean, std);
    EXPECT_LT(s, previous) << level;
    previous = s;
  }
  EXPECT_LT(previous, 0.5);
  // Unequal lengths: the longer one is cropped to the shorter's first rows.
  const ft::Matrix longer = wave_features(90, mean, std) + 0.3 * ft::Matrix::Ones(90, 659);
  EXPECT_DOUBLE_EQ(ft::feature_ssim(longer, x, mean, std), ft::feature_ssim(longer.topRows(60), x, mean, std));
  // A 7×7 window is accepted and also gives 1 on identical input.
  ft::SsimConfig seven;
  seven.window = 7;
  EXPECT_NEAR(ft::feature_ssim(x, x, mean, std, seven), 1.0, 1e-12);
}

TEST(MotionMetrics, SsimErrorsNameTheArgument) {
  const Eigen::VectorXd mean = Eigen::VectorXd::Zero(659), std = Eigen::VectorXd::Ones(659);
  const ft::Matrix x = wave_features(30, mean, std);
  expect_error([&] { ft::feature_ssim(x, x, Eigen::VectorXd::Zero(10), std); }, "'mean' has 10 values");
  expect_error([&] { ft::feature_ssim(x, x, mean, Eigen::VectorXd::Zero(659)); }, "'std' must be");
  expect_error([&] { ft::feature_ssim(x.leftCols(600), x, mean, std); }, "'generated' has 600 columns");
  expect_error([&] { ft::feature_ssim(x.topRows(5), x, mean, std); }, "window");
  ft::SsimConfig even;
  even.window = 8;
  expect_error([&] { ft::feature_ssim(x, x, mean, std, even); }, "'window'");
}

// ----------------------------------------------------------------------------- real data (BEAT2)

TEST(MotionMetrics, Beat2RecordingLooksLikeMocap) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::SmplxMotion m = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  const double fps = 20.0;
  const ft::Matrix p = ft::forward_kinematics(skel, ft::resample(m.clip, fps));
  ASSERT_EQ(p.cols(), 165);

  const ft::SmoothnessReport s = ft::measure_smoothness(p, fps);
  const ft::FootSkatingReport f = ft::measure_foot_skating(p, fps);
  // 4-second windows as clips: kinetic features, FD between the two halves of the talk, diversity.
  std::vector<ft::Matrix> windows;
  for (Eigen::Index start = 0; start + 80 <= p.rows(); start += 80) windows.push_back(p.middleRows(start, 80));
  const ft::Matrix kinetic = ft::kinetic_features(windows, fps);
  const Eigen::Index half = kinetic.rows() / 2;
  const double fd_halves = ft::frechet_distance(kinetic.topRows(half), kinetic.bottomRows(kinetic.rows() - half));
  const double div = ft::diversity(ft::apply_feature_scale(kinetic, ft::fit_feature_scale(kinetic)));
  // Speech onsets against gesture beats, and the same onsets moved by 0.37 s as a reference.
  const ft::DecodedAudio audio = ft::decode_audio(ft_test::shared_path("data/beat2/2_scott_0_1_1.wav"));
  const std::vector<double> onsets = ft::detect_onsets(audio.samples);
  std::vector<double> moved;
  for (double t : onsets) moved.push_back(t + 0.37);
  const ft::BeatReport beats = ft::beat_consistency(p, fps, onsets), beats_moved = ft::beat_consistency(p, fps, moved);

  std::printf("BEAT2 2_scott_0_1_1 at 20 fps, %ld frames (%.1f s):\n", long(p.rows()), p.rows() / fps);
  std::printf("  acceleration %.3f ± %.3f m/s²   jerk %.2f ± %.2f m/s³\n", s.acceleration.mean, s.acceleration.std,
              s.jerk.mean, s.jerk.std);
  std::printf("  foot skating %.4f of steps (%d/%d), %.2f mm/frame while skating, %.3f mm/frame in contact\n",
              f.skating_fraction, f.skating_steps, f.steps, f.mean_skating_speed_mm, f.mean_contact_speed_mm);
  std::printf("  kinetic FD first vs second half (%ld vs %ld 4-s windows) %.3f   diversity %.3f\n", long(half),
              long(kinetic.rows() - half), fd_halves, div);
  std::printf("  beat consistency %.3f (%d motion beats, %d onsets); onsets moved 0.37 s: %.3f\n", beats.score,
              beats.motion_beats, beats.onsets, beats_moved.score);

  EXPECT_GT(s.acceleration.mean, 0.1);  // a speaker: alive, but in the low m/s²
  EXPECT_LT(s.acceleration.mean, 10.0);
  EXPECT_GT(s.jerk.mean, s.acceleration.mean);  // at 20 fps mocap jerk exceeds acceleration numerically
  EXPECT_LT(s.jerk.mean, 300.0);
  EXPECT_LT(f.skating_fraction, 0.05);  // a standing speaker barely slides
  EXPECT_TRUE(std::isfinite(fd_halves));
  EXPECT_GT(div, 0.0);
  EXPECT_GT(beats.motion_beats, 50);
  EXPECT_GT(beats.score, 0.0);
  EXPECT_LT(beats.score, 1.0);
}

}  // namespace

// eval --speech's measures on real BEAT2 motion with its own speech: the issue's reference figures
// (body 0.13 m/s, hands 0.60 m/s, jerk 18 m/s³, no frame faster than 5 m/s); a copy with one-frame
// jumps of the right wrist's chain, as a flickering model makes, moves the jerk and the fast frames.
TEST(SpeechMotionMetrics, RealTalkReadsAsTheIssuesReferenceAndFlickerShows) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip = ft::resample(ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip, 20.0);
  const ft::DecodedAudio audio = ft::decode_audio(ft_test::shared_path("data/beat2/2_scott_0_1_1.wav"));
  const ft::MatrixF speech = ft::compute_audio_features(audio.samples);
  const std::vector<double> onsets = ft::onsets_from_audio_features(speech);
  const ft::SpeechMotionMetrics real = ft::measure_speech_motion(ft::forward_kinematics(skel, clip), speech, onsets);
  EXPECT_NEAR(real.body_speed, 0.13, 0.01);
  EXPECT_NEAR(real.hand_speed, 0.60, 0.03);
  EXPECT_NEAR(real.body_jerk, 18, 3);
  EXPECT_EQ(real.fast_frames, 0.0);
  EXPECT_GT(real.beat_consistency, 0.5);
  for (int f = 1; f < clip.frames(); f += 4)   // the right elbow (SMPL-X 19) snaps 70° for one frame in four
    clip.set_rotation(f, 19, clip.rotation(f, 19) * ft::Quat(Eigen::AngleAxisd(1.2, ft::Vec3::UnitY())));
  const ft::SpeechMotionMetrics flicker = ft::measure_speech_motion(ft::forward_kinematics(skel, clip), speech, onsets);
  EXPECT_GT(flicker.body_jerk, 3 * real.body_jerk);
  EXPECT_GT(flicker.fast_frames, 0.2);
  ft_test::expect_error([&] { ft::measure_speech_motion(ft::Matrix::Zero(3, 165), speech, onsets); }, "positions");
}

// eval --speech reports beat consistency's chance level on the very speech the subjects hear: the
// reference's real motion against each file's onsets. A subject that replays that motion whatever it
// hears scores exactly that level — it moves with no regard for the speech — and real motion on
// another recording of the same speaker scores about what it does on its own.
TEST(SpeechRealism, ReportsTheBeatScoreRealMotionGetsByChanceOnTheSameSpeech) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = ft::resample(ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip, 20.0);
  ft::TrainingDataset data;
  ft::DatasetClip real;
  real.id = "2_scott_0_1_1", real.source = "beat2";
  real.motion = ft::encode_features(skel, clip).cast<float>();
  real.audio = ft::compute_audio_features(ft::decode_audio(ft_test::shared_path("data/beat2/2_scott_0_1_1.wav")).samples);
  data.clips.push_back(real);
  const std::filesystem::path speech = ft_test::scratch_dir();
  std::filesystem::copy_file(ft_test::shared_path("data/beat/wav/2_scott_0_14_14.wav"), speech / "other_take.wav");

  const ft::Matrix replayed = ft::forward_kinematics(skel, ft::decode_features(skel, real.motion.cast<double>(), 20.0).clip);
  ft::EvalSubject replay{"replay", {}, [&](const ft::Timeline& t, bool) {
                           ft::GeneratedMotion m;
                           m.positions = replayed.topRows(Eigen::Index(t.segments.at(0).end * 20));
                           return m;
                         }};
  ft::SpeechRealismConfig config;
  config.speech_dir = speech.string(), config.max_seconds = 20, config.seeds = {1};
  const nlohmann::json report = ft::speech_realism(config, data, {replay});

  const nlohmann::json& chance = report["reference"]["beat_chance"];
  ASSERT_EQ(chance["files"].size(), 1u);
  EXPECT_EQ(chance["files"][0]["file"], "other_take.wav");
  const double replay_beat = report["subjects"]["replay"]["mean"]["beat_consistency"].get<double>();
  EXPECT_NEAR(chance["mean"].get<double>(), replay_beat, 1e-3);
  const double own = report["reference"]["mean"]["beat_consistency"].get<double>();
  std::printf("beat consistency: BEAT2 motion on its own speech %.3f, on another take (20 s) %.3f\n", own, replay_beat);
  EXPECT_GT(replay_beat, own - 0.1);   // high by chance: the issue's bar (own − 0.02) is within reach of unrelated motion
  // Beat alignment removes that chance level: unrelated motion aligns at ≈ 0, in the subject's figures
  // and in the chance block alike.
  const double replay_alignment = report["subjects"]["replay"]["mean"]["beat_alignment"].get<double>();
  EXPECT_NEAR(chance["alignment_mean"].get<double>(), replay_alignment, 1e-3);
  EXPECT_LT(std::abs(replay_alignment), 0.03);
  std::printf("beat alignment: BEAT2 motion on its own speech %.3f, on another take %.3f\n",
              report["reference"]["mean"]["beat_alignment"].get<double>(), replay_alignment);
  EXPECT_TRUE(report["subjects"]["replay"]["targets"].contains("beat_alignment_at_least_reference_minus_0.02"));
}
