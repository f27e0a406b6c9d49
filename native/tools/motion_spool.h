// The streamed outputs of `freetalker generate` (docs/TIMELINE.md, "Long talks"): the motion goes to
// spool files as it is decoded, and each output is assembled from them when the set is written, so the
// process holds one chunk of the talk however long it is.
//
//   MotionSpool spool(first_output, /*npz=*/true, /*bvh=*/true);
//   const MotionSink sink = spool.sink();
//   GeneratedMotion m = generate(timeline, config, progress, cancel, &sink);  // m holds no clip
//   outputs.write_all([&](auto& target, auto& temporary) { spool.write_npz(temporary, m); … });
//
// The spool folder sits beside the first output (".NAME.spool-PID", so on the disk the outputs go to,
// and checked writable with them) and is removed with the object, also on failure or Ctrl-C. The npz
// members are .npy files there, zipped by libzip from disk; the BVH is its header and the spooled
// lines. The result equals the in-memory writers' byte for byte (tests/python/test_long_talks.py).
#pragma once

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "freetalker/engine/generate.h"
#include "freetalker/io/npy.h"

namespace ft::cli {

class MotionSpool {
 public:
  MotionSpool(const std::string& beside, bool npz, bool bvh);
  ~MotionSpool();
  MotionSpool(const MotionSpool&) = delete;
  MotionSpool& operator=(const MotionSpool&) = delete;

  MotionSink sink();
  void write_npz(const std::string& path, const GeneratedMotion& streamed);  // frame_segment from `streamed`
  void write_bvh(const std::string& path);

 private:
  void start(int frames, int model_rows);
  void frames(int first, const MotionClip& chunk, const Matrix& positions);
  void features(const MatrixF& rows);

  std::filesystem::path dir_;
  bool npz_, bvh_;
  int frames_ = 0;
  std::unique_ptr<NpyStreamWriter> poses_, trans_, joints_, features_;
  std::ofstream lines_;
  std::string bvh_header_;
  double fps_ = 0;
};

}  // namespace ft::cli
