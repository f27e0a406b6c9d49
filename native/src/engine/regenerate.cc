// regenerate(): generate()'s pipeline with DoubleTake constrained to an earlier motion outside the
// regenerated segments, the span's root path matched to the base, and the base's frames copied back.
#include "freetalker/engine/regenerate.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/foot_planting.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/motion_stream.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/segment_label.h"
#include "generate_stages.h"

namespace ft {
namespace {

using generate_stages::SampleInputs;

[[noreturn]] void refuse(const Timeline& timeline, const std::string& why) {
  throw Error("regenerate: " + timeline.source + ": " + why);
}

// JSON positions → positions in Timeline::segments (sorted by start), each once.
std::vector<int> sorted_positions(const Timeline& timeline, const std::vector<int>& segments) {
  if (segments.empty()) refuse(timeline, "no segment to regenerate");
  std::set<int> positions;
  for (int index : segments) {
    const auto it = std::find_if(timeline.segments.begin(), timeline.segments.end(),
                                 [&](const TimelineSegment& s) { return s.index == index; });
    if (it == timeline.segments.end())
      refuse(timeline, "no segment at position " + std::to_string(index) + " (the timeline has " +
                           std::to_string(timeline.segments.size()) + " segments: positions 0–" +
                           std::to_string(int(timeline.segments.size()) - 1) + ")");
    positions.insert(int(it - timeline.segments.begin()));
  }
  return {positions.begin(), positions.end()};
}

// JSON position of the segment at sorted position p, for messages (−1 stays "a gap").
std::string segment_name(const Timeline& timeline, int p) {
  if (p < 0) return "a gap";
  if (p >= int(timeline.segments.size())) return "segment #" + std::to_string(p + 1);
  return segment_label(timeline.segments[size_t(p)].index);
}

// Model rows [lo, hi] of the plan's clips overlapping the spans, widened by one clip of context each side.
std::pair<int, int> clips_to_sample(const std::vector<TakeClip>& clips, const std::vector<RegeneratedSpan>& spans) {
  int lo = int(clips.size()), hi = -1;
  for (int i = 0; i < int(clips.size()); ++i)
    for (const RegeneratedSpan& s : spans)
      if (clips[size_t(i)].start < s.model_end && clips[size_t(i)].start + clips[size_t(i)].length > s.model_begin)
        lo = std::min(lo, i), hi = std::max(hi, i);
  return {std::max(0, lo - 1), std::min(int(clips.size()) - 1, hi + 1)};
}

// DoubleTake over clips [lo, hi] (shifted to start at row 0) under the base constraint; returns the
// normalised rows they cover, [clips[hi].end − clips[lo].start, 659] on the CPU.
torch::Tensor sample_constrained(const SampleInputs& in, const GeneratedMotion& base, const std::vector<double>& mask, int lo,
                                 int hi) {
  const int offset = in.clips[size_t(lo)].start;
  std::vector<TakeClip> clips(in.clips.begin() + lo, in.clips.begin() + hi + 1);
  for (TakeClip& c : clips) c.start -= offset;
  DoubleTakeIo io;
  io.total = clips.back().start + clips.back().length;
  const torch::Tensor features = torch::from_blob(const_cast<float*>(base.features.data()),
                                                  {base.features.rows(), base.features.cols()}, torch::kFloat);
  const torch::Tensor mean = in.model.bundle.mean.to(torch::kCPU, torch::kFloat), std = in.model.bundle.std.to(torch::kCPU, torch::kFloat);
  io.keep_target = ((features.narrow(0, offset, io.total) - mean) / std).contiguous();
  io.keep_mask = torch::from_blob(const_cast<double*>(mask.data() + offset), {io.total, 1}, torch::kDouble).to(torch::kFloat);
  io.audio = [&](int from, int count) { return in.conditions.speech_rows(offset + from, count); };
  torch::Tensor rows = torch::zeros({io.total, features.size(1)}, torch::kFloat);
  io.emit = [&](int from, const torch::Tensor& r) { rows.narrow(0, from, r.size(0)).copy_(r.to(torch::kCPU, torch::kFloat)); };
  double_take(in.model.bundle.denoiser, in.model.bundle.config.noise_schedule(), clips, io, in.take,
              in.hooks);
  return rows;
}

// The span's root yaw and ground velocities, nudged in proportion to 1 − mask so the span turns and
// travels as far as the base's did: decode_features integrates heading += yaw[k], ground += R(heading)·v[k],
// so after this every later frame stands where the base's stood.
void match_root_path(Matrix& rows, const MatrixF& base, const std::vector<double>& mask, const RegeneratedSpan& span) {
  using L = FeatureLayout;
  double free = 0, yaw_change = 0;
  for (int k = span.model_begin; k < span.model_end; ++k) {
    free += 1 - mask[size_t(k)];
    yaw_change += double(base(k, L::kRootYawVelocity)) - rows(k, L::kRootYawVelocity);
  }
  if (free <= 0) return;
  for (int k = span.model_begin; k < span.model_end; ++k) rows(k, L::kRootYawVelocity) += (1 - mask[size_t(k)]) * yaw_change / free;
  // Ground travelled over the span in the heading frame at its start (a common rotation of both paths).
  const auto travelled = [&](auto&& row) {
    double heading = 0;
    Vec3 d = Vec3::Zero();
    for (int k = span.model_begin; k < span.model_end; ++k) {
      heading += row(k, L::kRootYawVelocity);
      d += quat_about_y(heading) * Vec3(row(k, L::kRootVelocity), 0, row(k, L::kRootVelocity + 1));
    }
    return d;
  };
  const Vec3 missing = travelled([&](int k, int c) { return double(base(k, c)); }) - travelled([&](int k, int c) { return rows(k, c); });
  double heading = 0;
  for (int k = span.model_begin; k < span.model_end; ++k) {
    heading += rows(k, L::kRootYawVelocity);
    const Vec3 nudge = quat_about_y(heading).inverse() * (missing * ((1 - mask[size_t(k)]) / free));
    rows(k, L::kRootVelocity) += nudge.x();
    rows(k, L::kRootVelocity + 1) += nudge.z();
  }
}

// The base's feature rows with the spans replaced by the new (de-normalised, root-matched) ones; with
// `plant_feet_in_spans`, their feet planted (the steps inside each span: the base's rows stay as they are).
MatrixF splice_rows(const SampleInputs& in, const GeneratedMotion& base, const std::vector<double>& mask,
                    const std::vector<RegeneratedSpan>& spans, const torch::Tensor& sampled, int offset,
                    bool plant_feet_in_spans, FootPlantingStats& planted) {
  const Eigen::RowVectorXd mean = generate_stages::model_mean(in.model), std = generate_stages::model_std(in.model);
  const torch::Tensor cpu = sampled.contiguous();
  const Eigen::Map<const MatrixF> normalised(cpu.data_ptr<float>(), cpu.size(0), cpu.size(1));
  Matrix rows = base.features.cast<double>();
  for (const RegeneratedSpan& s : spans) {
    const int n = s.model_end - s.model_begin;
    rows.middleRows(s.model_begin, n) =
        (normalised.middleRows(s.model_begin - offset, n).cast<double>().array().rowwise() * std.array()).rowwise() + mean.array();
    if (plant_feet_in_spans) {
      FootPlanting planting(Skeleton::smplx_neutral(), kModelFps);
      const FootPlantingStats span = plant_feet(planting, rows.middleRows(s.model_begin, n));
      planted.steps += span.steps;
      planted.planted_steps += span.planted_steps;
    }
    if (s.model_end < in.plan.total_frames) match_root_path(rows, base.features, mask, s);
  }
  return rows.cast<float>();  // rows outside the spans are base.features cast there and back: exact
}

// Feature rows → the timeline's motion, then the base's frames verbatim outside the spans.
GeneratedMotion decode_and_keep(const SampleInputs& in, const GeneratedMotion& base, const std::vector<RegeneratedSpan>& spans,
                                MatrixF rows) {
  const int frames = in.timeline.output_frames();
  StreamingDecoder decoder(Skeleton::smplx_neutral(), Eigen::RowVectorXd::Zero(FeatureLayout::kDim),
                           Eigen::RowVectorXd::Ones(FeatureLayout::kDim), kModelFps, in.timeline.fps, frames, in.plan.total_frames);
  decoder.push(rows);
  GeneratedMotion out;
  out.fps = in.timeline.fps;
  decoder.finish(out.clip, out.positions);
  std::vector<bool> changed(size_t(frames), false);
  for (const RegeneratedSpan& s : spans) std::fill(changed.begin() + s.frame_begin, changed.begin() + s.frame_end, true);
  for (int f = 0; f < frames; ++f)
    if (!changed[size_t(f)]) {
      out.clip.rotations.row(f) = base.clip.rotations.row(f);
      out.clip.translation.row(f) = base.clip.translation.row(f);
      out.positions.row(f) = base.positions.row(f);
    }
  out.features = std::move(rows);
  return out;
}

nlohmann::json regeneration_report(const Timeline& timeline, const std::vector<int>& positions,
                                   const std::vector<RegeneratedSpan>& spans, int lo, int hi) {
  nlohmann::json segments = nlohmann::json::array(), out = nlohmann::json::array();
  for (int p : positions) segments.push_back(timeline.segments[size_t(p)].index);
  for (const RegeneratedSpan& s : spans)
    out.push_back({{"frames", {s.frame_begin, s.frame_end}},
                   {"seconds", {s.frame_begin / timeline.fps, s.frame_end / timeline.fps}},
                   {"model_frames", {s.model_begin, s.model_end}}});
  return {{"segments", segments}, {"spans", out}, {"sampled_clips", {lo, hi}}};
}

}  // namespace

std::vector<double> regeneration_mask(const Timeline& timeline, const TimelinePlan& plan, const std::vector<int>& segments) {
  const int total = plan.total_frames, transition = plan.config.handshake;  // the span DoubleTake hands over in
  std::vector<double> mask(size_t(total), 1.0);
  const auto model_frame = [&](double seconds) { return std::clamp(int(std::lround(seconds * plan.config.model_fps)), 0, total); };
  for (int p : sorted_positions(timeline, segments)) {
    const TimelineSegment& seg = timeline.segments[size_t(p)];
    const int begin = model_frame(seg.start), end = std::max(begin, model_frame(seg.end));
    std::fill(mask.begin() + begin, mask.begin() + end, 0.0);
    for (int r = 1; r <= transition; ++r) {
      const double keep = double(r) / (transition + 1);
      if (begin - r >= 0) mask[size_t(begin - r)] = std::min(mask[size_t(begin - r)], keep);
      if (end - 1 + r < total) mask[size_t(end - 1 + r)] = std::min(mask[size_t(end - 1 + r)], keep);
    }
  }
  return mask;
}

std::vector<RegeneratedSpan> regenerated_spans(const std::vector<double>& mask, const TimelinePlan& plan, const Timeline& timeline) {
  const int total = int(mask.size()), frames = timeline.output_frames();
  const int resampled = std::min(frames, resampled_frame_count(total, plan.config.model_fps, timeline.fps));
  std::vector<RegeneratedSpan> spans;
  for (int f = 0; f < total;) {
    if (mask[size_t(f)] >= 1) { ++f; continue; }
    RegeneratedSpan s;
    s.model_begin = f;
    while (f < total && mask[size_t(f)] < 1) ++f;
    s.model_end = f;
    // Decoded model frame k reads row k and row k − 1's velocities, so frames model_begin .. model_end
    // change; an output frame changes when either of its two resampling taps does.
    s.frame_begin = resampled, s.frame_end = frames;
    for (int o = 0; o < resampled; ++o) {
      const ResampleTap tap = resample_tap(o, total, plan.config.model_fps, timeline.fps);
      if (s.frame_begin == resampled && tap.i1 >= s.model_begin) s.frame_begin = o;
      if (tap.i0 > s.model_end) { s.frame_end = o; break; }
    }
    spans.push_back(s);
  }
  return spans;
}

void check_base(const Timeline& timeline, const TimelinePlan& plan, const GeneratedMotion& base) {
  const int frames = timeline.output_frames();
  if (base.fps != timeline.fps)
    refuse(timeline, "the base is at " + std::to_string(base.fps) + " fps, the timeline at " + std::to_string(timeline.fps) + " fps");
  if (base.clip.frames() != frames || base.positions.rows() != frames)
    refuse(timeline, "the base has " + std::to_string(base.clip.frames()) + " frames, the timeline " + std::to_string(frames) +
                         " (" + seconds_label(timeline.duration()) + " s): another duration");
  if (base.features.rows() == 0)
    refuse(timeline, "the base carries no model-rate feature rows ('features'); regenerate from an output of generate");
  if (base.features.rows() != plan.total_frames || base.features.cols() != FeatureLayout::kDim)
    refuse(timeline, "the base's features are " + std::to_string(base.features.rows()) + " × " +
                         std::to_string(base.features.cols()) + ", the timeline needs " + std::to_string(plan.total_frames) +
                         " × " + std::to_string(FeatureLayout::kDim));
  if (base.report.is_object() && base.report.contains("segments") && base.report["segments"].size() != timeline.segments.size())
    refuse(timeline, "the base has " + std::to_string(base.report["segments"].size()) + " segments, the timeline " +
                         std::to_string(timeline.segments.size()));
  if (base.frame_segment.empty()) return;
  if (base.frame_segment.size() != size_t(frames)) refuse(timeline, "the base's per-frame segments do not cover its frames");
  for (int f = 0; f < frames; ++f) {
    const int expected = timeline.segment_at((f + 0.5) / timeline.fps);
    if (base.frame_segment[size_t(f)] != expected)
      refuse(timeline, "base frame " + std::to_string(f) + " (" + seconds_label(f / timeline.fps) + " s) is in " +
                           segment_name(timeline, base.frame_segment[size_t(f)]) + ", the timeline puts it in " +
                           segment_name(timeline, expected) + ": the segments moved");
  }
}

GeneratedMotion regenerate(const Timeline& timeline, const GenerateConfig& config, const GeneratedMotion& base,
                           const std::vector<int>& segments, const std::function<void(const GenerateProgress&)>& progress,
                           const std::atomic<bool>* cancel) {
  const std::vector<int> positions = sorted_positions(timeline, segments);
  std::vector<double> mask;
  std::vector<RegeneratedSpan> spans;
  int lo = 0, hi = 0;
  FootPlantingStats planted;
  generate_stages::Stages stages;
  stages.planned = [&](const TimelinePlan& plan) {
    check_base(timeline, plan, base);
    mask = regeneration_mask(timeline, plan, segments);
    spans = regenerated_spans(mask, plan, timeline);
  };
  stages.sample = [&](const SampleInputs& in) {
    std::tie(lo, hi) = clips_to_sample(in.clips, spans);
    const auto started = generate_stages::Clock::now();
    const torch::Tensor sampled = sample_constrained(in, base, mask, lo, hi);
    in.seconds.sampling = generate_stages::seconds_since(started);
    const auto decoding = generate_stages::Clock::now();
    GeneratedMotion out = decode_and_keep(in, base, spans, splice_rows(in, base, mask, spans, sampled, in.clips[size_t(lo)].start,
                                                                          config.foot_planting, planted));
    in.seconds.decoding = generate_stages::seconds_since(decoding);
    return out;
  };
  GeneratedMotion out = generate_stages::generate_with(timeline, config, stages, progress, cancel);
  out.report["regenerated"] = regeneration_report(timeline, positions, spans, lo, hi);
  out.report["foot_planting"] = {{"enabled", config.foot_planting}, {"in", "the regenerated spans"},
                                 {"model_steps", planted.steps}, {"planted_steps", planted.planted_steps}};
  const bool marked = std::any_of(timeline.segments.begin(), timeline.segments.end(), [](const TimelineSegment& s) { return bool(s.arrive); });
  if (!timeline.keys.empty() || marked)
    out.report["notes"].push_back("regenerate keeps the base's path and poses: the timeline's keys and marks ('arrive') are "
                                  "not applied to the regenerated segments");
  return out;
}

}  // namespace ft
