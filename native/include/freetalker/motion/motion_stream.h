// Normalised feature rows → the timeline's motion, a chunk at a time, so generate() of a long talk holds
// one batch of rows besides the output instead of the whole talk in several forms.
//
//   ft::StreamingDecoder decoder(ft::Skeleton::smplx_neutral(), mean, std, 20.0, 30.0, out_frames, rows);
//   decoder.push(chunk);                 // MatrixF n × 659, normalised as the model emits them, in order
//   ...
//   ft::MotionClip clip;  ft::Matrix positions;
//   decoder.finish(clip, positions);     // exactly out_frames frames at 30 fps, and their joint positions
//
// The result equals the all-at-once path: de-normalise (row · std + mean), decode_features on every row,
// resample to the output fps (slerp + linear), cut or extend to out_frames by holding the last frame,
// forward kinematics.
//
//   decoder.set_sink([&](int first, const ft::MotionClip& frames, const ft::Matrix& positions) {...});
//   // each finished run of output frames goes to the sink as soon as it is ready, and nothing of the
//   // output is kept (finish() then gives an empty clip): memory stays flat however long the talk
#pragma once

#include <functional>

#include <Eigen/Core>

#include "freetalker/base/types.h"
#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

class StreamingDecoder {
 public:
  // total_rows: how many feature rows will be pushed in all (the resampler's end depends on it).
  StreamingDecoder(Skeleton skeleton, Eigen::RowVectorXd mean, Eigen::RowVectorXd std, double model_fps, double out_fps,
                   int out_frames, int total_rows);
  void push(const MatrixF& normalised_rows);  // throws ft::Error past total_rows or on a wrong width
  using FrameSink = std::function<void(int first_frame, const MotionClip& frames, const Matrix& positions)>;
  void set_sink(FrameSink sink);              // before the first push
  // Throws ft::Error unless every row was pushed. Moves the result out; the decoder is spent after.
  void finish(MotionClip& clip, Matrix& positions);

 private:
  void emit_ready(const MotionClip& decoded, int first_row);
  void deliver(int from, const MotionClip& frames);

  Skeleton skeleton_;
  Eigen::RowVectorXd mean_, std_;
  double model_fps_, out_fps_;
  int out_frames_, total_rows_, resampled_frames_;
  int rows_ = 0, next_frame_ = 0;
  DecodeState state_;
  MotionClip previous_;  // the last decoded model frame of the previous chunk (1 frame)
  MotionClip last_;      // the latest output frame (1 frame), held past the model's end
  MotionClip out_;       // the whole output, unless a sink takes it
  Matrix positions_;
  FrameSink sink_;
};

}  // namespace ft
