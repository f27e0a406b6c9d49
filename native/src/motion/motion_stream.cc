#include "freetalker/motion/motion_stream.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"

namespace ft {

StreamingDecoder::StreamingDecoder(Skeleton skeleton, Eigen::RowVectorXd mean, Eigen::RowVectorXd std, double model_fps,
                                   double out_fps, int out_frames, int total_rows)
    : skeleton_(std::move(skeleton)),
      mean_(std::move(mean)),
      std_(std::move(std)),
      model_fps_(model_fps),
      out_fps_(out_fps),
      out_frames_(out_frames),
      total_rows_(total_rows),
      previous_(0, 55, model_fps),
      last_(0, 55, out_fps),
      out_(0, 55, out_fps),  // allocated at the first push unless a sink takes the frames
      positions_(0, 3 * 55) {
  if (!(model_fps > 0) || !(out_fps > 0)) throw Error("StreamingDecoder: fps must be > 0");
  if (out_frames < 0 || total_rows < 1) throw Error("StreamingDecoder: needs ≥ 1 row and ≥ 0 output frames");
  if (mean_.size() != FeatureLayout::kDim || std_.size() != FeatureLayout::kDim)
    throw Error("StreamingDecoder: mean and std must hold 659 values");
  resampled_frames_ = resampled_frame_count(total_rows, model_fps, out_fps);  // as resample() of all rows
}

void StreamingDecoder::push(const MatrixF& normalised_rows) {
  if (normalised_rows.cols() != FeatureLayout::kDim)
    throw Error("StreamingDecoder: rows must have 659 columns, got " + std::to_string(normalised_rows.cols()));
  if (rows_ + normalised_rows.rows() > total_rows_)
    throw Error("StreamingDecoder: " + std::to_string(rows_ + normalised_rows.rows()) + " rows pushed, expected " +
                std::to_string(total_rows_));
  if (normalised_rows.rows() == 0) return;
  if (!sink_ && out_.frames() == 0 && out_frames_ > 0) {
    out_ = MotionClip(out_frames_, 55, out_fps_);
    positions_.resize(out_frames_, 3 * 55);
  }
  const Matrix rows = (normalised_rows.cast<double>().array().rowwise() * std_.array()).rowwise() + mean_.array();
  const DecodedMotion decoded = decode_features(skeleton_, rows, model_fps_, state_);
  const int first_row = rows_;
  rows_ += int(rows.rows());
  emit_ready(decoded.clip, first_row);
  previous_ = MotionClip(1, 55, model_fps_);
  previous_.rotations.row(0) = decoded.clip.rotations.row(decoded.clip.frames() - 1);
  previous_.translation.row(0) = decoded.clip.translation.row(decoded.clip.frames() - 1);
}

void StreamingDecoder::set_sink(FrameSink sink) {
  if (rows_ > 0) throw Error("StreamingDecoder: set_sink after the first push");
  sink_ = std::move(sink);
}

void StreamingDecoder::emit_ready(const MotionClip& decoded, int first_row) {
  const int last = first_row + decoded.frames() - 1;  // model frames [first_row − 1, last] are at hand
  const auto frame = [&](int i, int joint) {
    return i < first_row ? previous_.rotation(0, joint) : decoded.rotation(i - first_row, joint);
  };
  const auto translation = [&](int i) -> Vec3 {
    if (i < first_row) return previous_.translation.row(0).transpose();
    return decoded.translation.row(i - first_row).transpose();
  };
  const int limit = std::min(resampled_frames_, out_frames_), from = next_frame_;
  int ready = from;
  while (ready < limit && resample_tap(ready, total_rows_, model_fps_, out_fps_).i1 <= last) ++ready;
  const int end = rows_ == total_rows_ ? out_frames_ : ready;  // past the model's end: hold the last frame
  if (end <= from) return;
  MotionClip part(end - from, 55, out_fps_);
  for (int f = from; f < ready; ++f) {
    const ResampleTap tap = resample_tap(f, total_rows_, model_fps_, out_fps_);
    part.translation.row(f - from) = ((1.0 - tap.u) * translation(tap.i0) + tap.u * translation(tap.i1)).transpose();
    for (int j = 0; j < 55; ++j) part.set_rotation(f - from, j, slerp(frame(tap.i0, j), frame(tap.i1, j), tap.u));
  }
  for (int f = ready; f < end; ++f) {  // as generate() always has: the last resampled frame, held
    const bool fresh = ready > from;
    part.rotations.row(f - from) = fresh ? part.rotations.row(ready - 1 - from) : last_.rotations.row(0);
    part.translation.row(f - from) = fresh ? part.translation.row(ready - 1 - from) : last_.translation.row(0);
  }
  next_frame_ = end;
  last_ = MotionClip(1, 55, out_fps_);
  last_.rotations.row(0) = part.rotations.row(part.frames() - 1);
  last_.translation.row(0) = part.translation.row(part.frames() - 1);
  deliver(from, part);
}

void StreamingDecoder::deliver(int from, const MotionClip& frames) {
  const Matrix positions = forward_kinematics(skeleton_, frames);
  if (sink_) return sink_(from, frames, positions);
  out_.rotations.middleRows(from, frames.frames()) = frames.rotations;
  out_.translation.middleRows(from, frames.frames()) = frames.translation;
  positions_.middleRows(from, frames.frames()) = positions;
}

void StreamingDecoder::finish(MotionClip& clip, Matrix& positions) {
  if (rows_ != total_rows_)
    throw Error("StreamingDecoder: " + std::to_string(rows_) + " of " + std::to_string(total_rows_) + " rows pushed");
  clip = std::move(out_);
  positions = std::move(positions_);
}

}  // namespace ft
