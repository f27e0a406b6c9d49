// Foot planting: a generated foot that stands on the floor does not slide (issue 16's walking glides).
//
//   ft::FootPlanting planting(ft::Skeleton::smplx_neutral(), 20.0);      // FootPlantingConfig{} defaults
//   ft::FootPlantingStats s = ft::plant_feet(planting, rows);  // de-normalised 659-d rows, changed in place
//
//   // or a chunk at a time, as the sampler emits rows (rows must come in order):
//   ft::FootPlanting::Ready r = planting.push(chunk);  // ground velocities of rows r.first … now final
//   ...  r = planting.finish();                        // the rest
//
// decode_features carries the root from frame t − 1 to t by row t − 1's ground velocity (motion_features.h).
// A foot joint's step between the two frames is that velocity plus its own step in the ric channels
// (rotated by row t − 1's yaw velocity), in frame t's heading frame. A foot is planted when both frames
// hold it within `contact_height` of where it stands in the rest pose and it moves slower than
// `max_slip_speed` (faster is a foot swinging, not slipping); of the planted foot joints the one that
// moves least is the stance foot, and its step is what row t − 1's velocity loses, so the foot stays put
// and the body moves over it. The per-row corrections are spread by a Gaussian of `smoothing_frames`
// (their sum, the drift removed, stays the same): taken raw, the body would inherit every frame's jitter
// of the foot and jolt where a stance begins or ends. Only the ground velocity (columns 1–2) changes:
// poses, heights and turns are the model's. A row is final once the rows `radius()` + 1 after it are in.
#pragma once

#include <array>
#include <deque>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct FootPlantingConfig {
  // m above the joint's rest height over the floor. Real stance feet stand higher than the rest pose says:
  // BEAT2's speaker (2_scott_0_1_1) stands on a toe joint 6.4 cm over the clip's floor; at 5 cm that stance
  // foot was not a candidate and his other, stepping foot was "planted" (the root jolted 21 mm in a frame).
  double contact_height = 0.08;
  double max_slip_speed = 1.5;   // m/s, horizontal: a stance foot gliding at walking speed is still caught
  double smoothing_frames = 2.0; // σ of the Gaussian over the corrections, model frames (0 = raw)
  void validate() const;         // throws ft::Error naming the bad field
};

struct FootPlantingStats {
  int steps = 0;            // frame-to-frame steps looked at
  int planted_steps = 0;    // of them, those with a foot planted
  double mean_slip_mm = 0;  // the planted foot's step before planting, mean over planted steps
};

class FootPlanting {
 public:
  static constexpr std::array<int, 4> kFootJoints = {7, 8, 10, 11};  // ankles, then toes (SMPL-X)
  FootPlanting(const Skeleton& skeleton, double fps, FootPlantingConfig config = {});

  struct Ready {
    int first = 0;          // the first row these velocities belong to
    Matrix velocity;        // rows × 2: planted ground velocity (x, z) of rows first, first + 1, …
  };
  // rows: the next n × 659 rows, de-normalised. Throws ft::Error on a wrong width or after finish().
  Ready push(const Eigen::Ref<const Matrix>& rows);
  Ready finish();          // every row not yet final; the planting is spent after
  int radius() const { return int(weights_.size()) - 1; }
  const FootPlantingStats& stats() const { return stats_; }

 private:
  struct Row {
    double yaw_velocity = 0;
    Vec3 velocity = Vec3::Zero();        // ground velocity, y = 0
    std::array<Vec3, 4> feet;            // ric positions of kFootJoints
  };
  Row read(const Eigen::Ref<const Matrix>& rows, int t) const;
  Vec3 slip(const Row& before, const Row& after);   // the correction of `before`'s velocity (0: none)
  Ready release(int end);                           // rows [final_, end) made final

  std::array<double, 4> contact_ceiling_{};  // per foot joint: rest height over the floor + contact_height
  double max_slip_per_frame_ = 0;
  std::vector<double> weights_;              // the Gaussian's half, weights_[k] for offsets ±k, sum 1
  std::deque<Row> rows_;                     // rows [final_, rows pushed): not yet final
  std::deque<Vec3> corrections_;             // raw corrections of rows [final_ − radius, rows with a successor)
  int final_ = 0, pushed_ = 0;
  bool finished_ = false;
  FootPlantingStats stats_;
};

// The whole motion at once: `rows` (de-normalised) planted in place; what planting did.
FootPlantingStats plant_feet(FootPlanting& planting, Eigen::Ref<Matrix> rows);

}  // namespace ft
