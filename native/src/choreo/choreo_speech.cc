// Speech-driven choreography: co-speech beat gestures timed on the speech's onsets, their size following
// its loudness, hands resting between phrases, now and then a deictic (pointing) or iconic ("this wide")
// phrase, head nods on the strongest beats, while standing or walking.
//
// A beat stroke is asymmetric on purpose: a slow preparation lifts the hand (0.3 s), a fast stroke drops
// it through the onset (0.12 s, fastest AT the onset). So the hand-speed peaks sit on the onsets, which
// is what makes speech → gesture timing learnable from these clips.
#include <algorithm>
#include <cmath>

#include "choreo/choreo_performance.h"
#include "freetalker/base/error.h"

namespace ft {
namespace {

using choreo::deg;
using choreo::ease;
using choreo::kPi;
using choreo::side_sign;

struct Stroke {
  double time, strength;  // strength in [0, 1] from the loudness at the onset
};

// Stroke shape around its onset (τ = t − onset): eased up over [−0.36, −0.06], down over [−0.06, 0.06].
double stroke_shape(double tau) {
  if (tau < -0.36 || tau >= 0.06) return 0.0;
  if (tau < -0.06) return ease((tau + 0.36) / 0.3);
  return 1.0 - ease((tau + 0.06) / 0.12);
}

double energy_at(const SpeechCue& cue, double t, double fps) {
  if (cue.energy.empty()) return 0.0;
  const int k = std::clamp(static_cast<int>(std::lround(t * fps)), 0, static_cast<int>(cue.energy.size()) - 1);
  return std::clamp(cue.energy[static_cast<size_t>(k)], 0.0, 1.0);
}

// The loudest onsets, at most one per `spacing` seconds, skipping near-silent ones.
std::vector<Stroke> pick_strokes(const SpeechCue& cue, double fps, double spacing) {
  std::vector<Stroke> all;
  for (double t : cue.onsets) {
    const double e = energy_at(cue, t + 0.03, fps);  // loudness just after the onset
    if (e > 0.15 && t >= 0 && t <= cue.seconds) all.push_back({t, e});
  }
  std::sort(all.begin(), all.end(), [](const Stroke& a, const Stroke& b) { return a.strength > b.strength; });
  std::vector<Stroke> kept;
  for (const Stroke& s : all) {
    bool free = true;
    for (const Stroke& k : kept) free = free && std::abs(k.time - s.time) >= spacing;
    if (free) kept.push_back(s);
  }
  std::sort(kept.begin(), kept.end(), [](const Stroke& a, const Stroke& b) { return a.time < b.time; });
  return kept;
}

struct Phrase {
  double start, end;
  int kind;  // 0 beat, 1 deictic, 2 iconic
};

std::vector<Phrase> find_phrases(const SpeechCue& cue, double fps, double pause, choreo::Rng& rng) {
  std::vector<Phrase> out;
  const int n = static_cast<int>(cue.energy.size());
  double start = -1, last_loud = -1;
  for (int k = 0; k <= n; ++k) {
    const double t = k / fps;
    const bool loud = k < n && cue.energy[static_cast<size_t>(k)] > 0.12;
    if (loud) {
      if (start < 0) start = t;
      last_loud = t;
    } else if (start >= 0 && (k == n || t - last_loud >= pause)) {
      if (last_loud - start > 0.25) out.push_back({start, last_loud, 0});
      start = -1;
    }
  }
  for (auto& p : out) {
    const double u = rng.unit();
    p.kind = u < 0.72 ? 0 : u < 0.86 ? 1 : 2;
    if (p.kind == 1 && p.end - p.start > 2.5) p.kind = 0;  // nobody points through a long sentence
  }
  return out;
}

void resize(choreo::Performance& p, int frames) {
  const auto fit = [frames](auto& v) { v.resize(static_cast<size_t>(frames), v.back()); };
  fit(p.pelvis), fit(p.yaw), fit(p.pelvis_tilt), fit(p.support), fit(p.neck), fit(p.head);
  for (auto& f : p.feet) fit(f.ankle), fit(f.yaw), fit(f.pitch), fit(f.planted);
  for (auto& s : p.spine) fit(s);
  for (auto& c : p.collar) fit(c);
  for (auto& a : p.arm) fit(a.reach), fit(a.target), fit(a.pole), fit(a.palm), fit(a.relaxed), fit(a.wrist_flex);
  for (auto& h : p.hand) fit(h.curl), fit(h.spread);
  p.frames = frames;
}

}  // namespace

void SpeechGestureOptions::validate() const {
  if (!(locomotion_probability >= 0 && locomotion_probability <= 1))
    throw Error("speech gesture option 'locomotion_probability' must lie in [0, 1]");
  if (!(stroke_spacing >= 0.1 && stroke_spacing <= 2)) throw Error("speech gesture option 'stroke_spacing' must lie in [0.1, 2] s");
  if (!(phrase_pause >= 0.1 && phrase_pause <= 3)) throw Error("speech gesture option 'phrase_pause' must lie in [0.1, 3] s");
}

ChoreoClip choreograph_speech(const SpeechCue& cue, std::uint64_t seed, const Skeleton& skeleton,
                              const ChoreoOptions& options, const SpeechGestureOptions& speech) {
  options.validate();
  speech.validate();
  if (!(cue.seconds > 0.2) || !std::isfinite(cue.seconds)) throw Error("speech cue: 'seconds' must be > 0.2");
  const choreo::Body body(skeleton);
  choreo::Rng rng(seed);
  const double fps = options.fps;
  const int frames = cue.frames > 0 ? cue.frames : static_cast<int>(std::lround(cue.seconds * fps)) + 1;

  // Lower body: stand (weight shifts), or walk / turn while talking.
  ChoreoClip out;
  out.action = "speech";
  out.actions = {"speech"};
  choreo::Performance p;
  std::string walk;
  if (rng.chance(speech.locomotion_probability)) {
    static const StageAction kWalks[] = {StageAction::walk_forward, StageAction::walk_left, StageAction::walk_right,
                                         StageAction::walk_backward, StageAction::turn_left, StageAction::turn_right,
                                         StageAction::step_aside_left, StageAction::step_aside_right};
    const StageAction a = kWalks[rng.below(8)];
    ChoreoOptions o = options;
    o.min_seconds = o.max_seconds = std::max(1.0, (frames - 1) / fps);
    p = choreo::build_locomotion(a, body, rng, o);
    resize(p, frames);
    walk = stage_action_name(a);
    out.actions.push_back(walk);
  } else {
    p = choreo::stand_still(body, frames, fps, rng.uniform(0.15, 0.26));
    for (int side = 0; side < 2; ++side) {
      const Vec3 relaxed(rng.uniform(0.08, 0.2), rng.uniform(0.0, 0.1), rng.uniform(0.2, 0.5));
      for (auto& r : p.arm[side].relaxed) r = relaxed;
    }
    choreo::add_weight_shifts(p, rng, rng.uniform(0.3, 0.8));
    choreo::pelvis_from_feet(p, body, rng.uniform(0.005, 0.015));
  }

  const std::vector<Stroke> strokes = pick_strokes(cue, fps, speech.stroke_spacing);
  const std::vector<Phrase> phrases = find_phrases(cue, fps, speech.phrase_pause, rng);
  const double u = rng.unit();
  const int hands = u < 0.4 ? 1 : u < 0.65 ? 0 : 2;  // 0 left, 1 right, 2 both (subject's sides)
  const double size = rng.uniform(0.7, 1.3);
  const Vec3 base(rng.uniform(0.14, 0.24), rng.uniform(-0.28, -0.12), rng.uniform(0.22, 0.32));
  const Vec3 point_dir = Vec3(rng.uniform(0.0, 0.5), rng.uniform(-0.25, 0.05), 1).normalized();
  choreo::Wiggle gaze(rng, 0.08), lean(rng, 0.1);
  const double gaze_amp = deg(rng.uniform(5, 18));
  int deictic = 0, iconic = 0;
  for (const auto& ph : phrases) deictic += ph.kind == 1, iconic += ph.kind == 2;

  for (int t = 0; t < frames; ++t) {
    const double time = p.time(t);
    // Hands up for a phrase (a little before it starts), down again after a pause.
    double up = 0, stroke = 0, nod = 0;
    int kind = 0;
    double progress = 0;
    for (const auto& ph : phrases) {
      // Up 0.3 s before the phrase, down over 0.35 s from just before its end: a short pause between
      // sentences half-lowers the hands, a long one rests them.
      const double w = choreo::envelope(time, ph.start - 0.3, 0.3, ph.end + 0.25, 0.35);
      if (w > up) {
        up = w;
        kind = ph.kind;
        progress = choreo::clamp01((time - ph.start) / std::max(0.3, ph.end - ph.start));
      }
    }
    up *= ease(time / 0.5);  // a clip starts with the hands at rest even when the speech starts at once
    for (const Stroke& s : strokes) {
      const double g = (0.35 + 0.65 * s.strength) * stroke_shape(time - s.time);
      stroke = std::max(stroke, g);
      if (s.strength > 0.6) nod = std::max(nod, g);
    }
    const double amp = 0.11 * size;
    for (int side = 0; side < 2; ++side) {
      const bool active = hands == 2 || hands == side;
      choreo::ArmTrack& a = p.arm[side];
      const auto sided = [&](const Vec3& v) { return Vec3(side_sign(side) * v.x(), v.y(), v.z()); };
      if (!active) continue;
      Vec3 target, palm;
      Vec3 pole = sided(Vec3(1, -1, -0.3));
      if (kind == 1 && (side == hands || (hands == 2 && side == 1))) {  // deictic: point, beats as small jabs
        const Vec3 shoulder = sided(Vec3(0.17, 0.14, -0.02));
        const Vec3 d = Vec3(side_sign(side) * std::abs(point_dir.x()), point_dir.y(), point_dir.z());
        target = shoulder + (0.72 + 0.05 * stroke) * d;
        palm = Vec3(0, -1, 0.1);
        for (int f = 0; f < 5; ++f) p.hand[side].curl[t][f] += up * ((f == 1 ? 0.0 : f == 0 ? 0.5 : 0.9) - p.hand[side].curl[t][f]);
      } else {
        Vec3 spot = base;
        if (kind == 2) spot.x() = 0.05 + 0.22 * ease(progress);  // iconic: the hands spread apart
        // The stroke drops the hand and flicks it out a little; the preparation lifts it back.
        target = sided(spot + amp * stroke * Vec3(0.25, 1.0, -0.35) - Vec3(0, 0.5 * amp, 0));
        palm = kind == 2 ? sided(Vec3(-1, 0.3, 0.2)) : sided(Vec3(-0.4, 0.7, 0.3));
        a.wrist_flex[t] += up * (0.15 - 0.35 * stroke);
        for (int f = 0; f < 5; ++f) p.hand[side].curl[t][f] += up * (0.12 + 0.05 * f - p.hand[side].curl[t][f]);
      }
      if (up > 0) {
        if (a.reach[t] <= 0) a.target[t] = target, a.pole[t] = pole, a.palm[t] = palm;
        a.reach[t] = std::max(a.reach[t], up);
      }
    }
    p.head[t] += Vec3(deg(5) * nod * size - deg(1.5) * up, gaze_amp * gaze(time), 0);
    p.spine[1][t].x() += deg(2) * stroke * up + deg(1.5) * lean(time);
  }
  choreo::add_breathing_and_hands(p, rng, 1.0);
  choreo::add_follow_through(p);
  p.params["gesture_hand"] = hands == 2 ? "both" : hands == 0 ? "left" : "right";
  p.params["strokes"] = strokes.size();
  p.params["phrases"] = phrases.size();
  p.params["deictic_phrases"] = deictic;
  p.params["iconic_phrases"] = iconic;
  const bool mirrored = rng.chance(options.mirror_probability);
  if (mirrored) {  // the speech has no sides: mirroring only varies the body (mirror() swaps the words)
    choreo::mirror(p);
    if (!walk.empty()) walk = stage_action_name(mirrored_action(stage_action_from_name(walk)));
  }
  out.actions = {"speech"};
  if (!walk.empty()) out.actions.push_back(walk);
  out.params = p.params;
  out.params["mirrored"] = mirrored;
  out.params["seconds"] = p.seconds();
  if (!walk.empty()) out.params["walk"] = walk;
  out.clip = choreo::realise(p, body);
  if (!walk.empty()) {
    choreo::Rng caption_rng(seed ^ 0x5eedULL);
    const auto motion = choreo::caption_action(walk, p.params, caption_rng, options.captions_per_clip);
    static const char* kWhile[] = {" while talking", " while speaking", " and talks", " and gestures while speaking"};
    for (size_t i = 0; i < motion.size(); ++i) out.captions.push_back(motion[i] + kWhile[(seed + i) % 4]);
  }
  return out;
}

}  // namespace ft
