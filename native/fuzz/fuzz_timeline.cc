// libFuzzer target for the timeline JSON (parse_timeline_text, the path load_timeline takes): any text
// must give a Timeline or an ft::Error, never a crash, hang, escaping nlohmann/std exception or
// sanitizer report. What parses must be what the header promises (sorted, in range, no overlaps),
// come back unchanged through timeline_to_json, and plan into a clip chain that keeps plan_timeline's
// invariants, since generate() trusts both.
//
//   build-fuzz/fuzz/fuzz_timeline -max_len=65536 -timeout=10 corpus/ tests/fuzz_corpus/timeline/
//
// Relative audio paths resolve against a scratch folder in /dev/shm holding empty "speech.wav" and
// "addon_demo_speech.wav" (a timeline only checks that the file exists), so the seeds' audio segments
// parse and the mutations reach audio_offset and the rest of a speech segment.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"

namespace {

namespace fs = std::filesystem;

fs::path& audio_dir() {
  static fs::path dir;
  return dir;
}

void remove_audio_dir() {
  std::error_code ignored;
  fs::remove_all(audio_dir(), ignored);
}

bool same_segment(const ft::TimelineSegment& a, const ft::TimelineSegment& b) {
  return a.index == b.index && a.start == b.start && a.end == b.end && a.text == b.text && a.audio == b.audio &&
         a.audio_offset == b.audio_offset && a.gamma == b.gamma && a.seed == b.seed;
}

// Header promises for a parsed timeline; a broken one aborts (a bug, not bad input).
void check_valid(const ft::Timeline& t) {
  if (!(t.fps > 0 && t.fps <= 1000) || t.segments.empty()) std::abort();
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    const ft::TimelineSegment& s = t.segments[i];
    if (!(s.start >= 0 && s.end > s.start && s.end <= ft::kMaxTimelineSeconds)) std::abort();
    if (!(s.gamma >= ft::kGammaMin && s.gamma <= ft::kGammaMax) || !(s.audio_offset >= 0)) std::abort();
    if (s.index < 0 || s.index >= static_cast<int>(t.segments.size())) std::abort();
    if (i > 0 && s.start < t.segments[i - 1].end) std::abort();
    if (t.segment_at(s.start) != static_cast<int>(i)) std::abort();
  }
  if (t.output_frames() < 0) std::abort();
}

// plan_timeline's documented chain: starts at 0, each clip overlaps the last by h, ends at total_frames.
void check_plan(const ft::Timeline& t) {
  ft::TimelinePlan plan;
  try {
    plan = ft::plan_timeline(t);
  } catch (const ft::Error&) {
    return;  // documented for a timeline shorter than one model frame
  }
  const int h = plan.config.handshake;
  if (plan.clips.empty() || plan.clips.front().start != 0 || plan.clips.back().end() != plan.total_frames) std::abort();
  if (static_cast<int>(plan.frame_segment.size()) != plan.total_frames) std::abort();
  for (std::size_t i = 0; i < plan.clips.size(); ++i) {
    const ft::PlannedClip& c = plan.clips[i];
    if (c.length > plan.config.max_frames || c.length <= 0) std::abort();
    if (c.segment < -1 || c.segment >= static_cast<int>(t.segments.size())) std::abort();
    if (i > 0 && c.start != plan.clips[i - 1].end() - h) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  audio_dir() = fs::path("/dev/shm") / ("ft-fuzz-timeline-" + std::to_string(getpid()));
  fs::create_directories(audio_dir());
  for (const char* name : {"speech.wav", "addon_demo_speech.wav"}) std::ofstream(audio_dir() / name);
  std::atexit(remove_audio_dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string base_dir = audio_dir().string();
  ft::Timeline t;
  try {
    t = ft::parse_timeline_text(text, base_dir, "fuzz.json");
  } catch (const ft::Error&) {
    return 0;  // rejected with a message: fine
  }
  check_valid(t);
  // Everything below must accept what the parser accepted: an exception escaping here aborts.
  const ft::Timeline again = ft::parse_timeline(ft::timeline_to_json(t), base_dir, "fuzz-rewritten.json");
  if (again.fps != t.fps || again.seed != t.seed || again.segments.size() != t.segments.size()) std::abort();
  for (std::size_t i = 0; i < t.segments.size(); ++i)
    if (!same_segment(t.segments[i], again.segments[i])) std::abort();
  check_plan(t);
  return 0;
}
