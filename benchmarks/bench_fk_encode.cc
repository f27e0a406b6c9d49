// Prints FK and 659-d encode/decode throughput of the native core on a 10,000-frame motion.
//   build/bin/bench_fk_encode [frames=10000] [repeats=5]
// benchmarks/bench_fk_encode.py runs the same steps next to a numpy implementation in one process.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"

namespace {

template <typename F>
double best_seconds(int repeats, F&& run) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(frames, 55, 20.0);
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 0.3);
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < 55; ++j) clip.set_rotation(t, j, ft::quat_from_axis_angle({n(rng), n(rng), n(rng)}));
    clip.translation.row(t) << 0.01 * t, 0.3, 0.0;
  }
  ft::Matrix positions, features;
  const double fk = best_seconds(repeats, [&] { positions = ft::forward_kinematics(skeleton, clip); });
  const double enc = best_seconds(repeats, [&] { features = ft::encode_features(skeleton, clip); });
  const double dec = best_seconds(repeats, [&] { ft::decode_features(skeleton, features); });
  std::printf("frames %d, best of %d runs\n", frames, repeats);
  std::printf("  forward kinematics     %8.2f ms  %10.0f frames/s\n", fk * 1e3, frames / fk);
  std::printf("  encode (FK + 659-d)    %8.2f ms  %10.0f frames/s\n", enc * 1e3, frames / enc);
  std::printf("  decode (659-d → clip)  %8.2f ms  %10.0f frames/s\n", dec * 1e3, frames / dec);
  return 0;
}
