// Baseline (b) of evaluation.h: nearest-neighbour retrieval of a training clip.
#include "freetalker/eval/evaluation_baselines.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/conditions/text_tokenizer.h"
#include "freetalker/eval/evaluation.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

// Words every caption has ("a person ... with the ..."): they would make every caption look alike.
const std::set<std::string> kStopWords = {"a", "an", "the", "person", "someone", "man", "woman", "speaker", "presenter",
                                          "figure", "their", "his", "her", "its", "and", "with", "to", "of", "in",
                                          "while", "then", "it", "is", "at", "on"};

std::set<std::string> content_words(const std::string& text) {
  std::set<std::string> out;
  for (const auto& t : tokenize(text))
    if (!kStopWords.count(t)) out.insert(t);
  return out;
}

double jaccard(const std::set<std::string>& a, const std::set<std::string>& b) {
  if (a.empty() && b.empty()) return 0.0;
  int common = 0;
  for (const auto& w : a) common += b.count(w) ? 1 : 0;
  return double(common) / double(a.size() + b.size() - common);
}

// Mean and std of the MFCC, energy and pitch columns: a coarse voice-and-prosody signature.
Eigen::RowVectorXd audio_signature(const MatrixF& audio) {
  std::vector<int> cols;
  for (int c = kAudioMfcc; c < kAudioMfcc + kAudioMfccCount; ++c) cols.push_back(c);
  for (int c : {kAudioEnergy, kAudioDeltaEnergy, kAudioPitch, kAudioDeltaPitch}) cols.push_back(c);
  Eigen::RowVectorXd s(2 * cols.size());
  for (size_t k = 0; k < cols.size(); ++k) {
    const Eigen::VectorXd col = audio.col(cols[k]).cast<double>();
    const double mean = col.mean();
    s(Eigen::Index(k)) = mean;
    s(Eigen::Index(cols.size() + k)) = std::sqrt((col.array() - mean).square().mean());
  }
  return s;
}

struct Library {
  struct Entry {
    MatrixF motion;   // float, as stored: the whole train split is held
    std::vector<std::set<std::string>> captions;
    Eigen::RowVectorXd audio;   // empty without speech
  };
  std::vector<Entry> entries;
  Eigen::RowVectorXd audio_scale;

  // The best entry among those with ≥ frames rows (else the longest overall); ties → the first.
  const Entry& pick(const ClipRequest& r) const {
    const bool by_text = !r.text.empty() && (r.audio.size() == 0 || r.gamma >= 0.5);
    const std::set<std::string> words = by_text ? content_words(r.text) : std::set<std::string>();
    const Eigen::RowVectorXd signature = (!by_text && r.audio.size() > 0) ? audio_signature(r.audio) : Eigen::RowVectorXd();
    const Entry* best = nullptr;
    double best_score = -1e300;
    size_t longest = 0;
    for (size_t i = 0; i < entries.size(); ++i) {
      if (entries[i].motion.rows() > entries[longest].motion.rows()) longest = i;
      const Entry& e = entries[i];
      if (e.motion.rows() < r.frames) continue;
      double score;
      if (by_text) {
        if (e.captions.empty()) continue;
        score = 0;
        for (const auto& c : e.captions) score = std::max(score, jaccard(words, c));
      } else if (signature.size() > 0) {
        if (e.audio.size() == 0) continue;
        score = -((e.audio - signature).array() / audio_scale.array()).matrix().squaredNorm();
      } else {
        continue;
      }
      if (score > best_score) best_score = score, best = &e;
    }
    return best ? *best : entries[longest];
  }

  Matrix rows(const ClipRequest& r) const {
    const Entry& e = pick(r);
    Matrix out(r.frames, e.motion.cols());
    for (int f = 0; f < r.frames; ++f) out.row(f) = e.motion.row(std::min<Eigen::Index>(f, e.motion.rows() - 1)).cast<double>();
    return out;
  }
};

}  // namespace

EvalSubject nearest_neighbour_subject(const TrainingDataset& train) {
  auto library = std::make_shared<Library>();
  for (const DatasetClip& clip : train.clips) {
    Library::Entry e;
    e.motion = clip.motion;
    for (const auto& c : clip.captions) e.captions.push_back(content_words(c));
    if (clip.audio.size() > 0 && clip.audio.cols() > kAudioOnset) e.audio = audio_signature(clip.audio);
    library->entries.push_back(std::move(e));
  }
  if (library->entries.empty()) throw Error("nearest neighbour: the training split has no clips");
  // Per-dimension std of the signatures, so MFCC 0 (large) does not outweigh pitch.
  std::vector<const Eigen::RowVectorXd*> signatures;
  for (const auto& e : library->entries)
    if (e.audio.size() > 0) signatures.push_back(&e.audio);
  if (!signatures.empty()) {
    const Eigen::Index d = signatures.front()->size();
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(d), sq = Eigen::RowVectorXd::Zero(d);
    for (const auto* s : signatures) mean += *s, sq += s->cwiseProduct(*s);
    mean /= double(signatures.size());
    sq /= double(signatures.size());
    library->audio_scale = (sq - mean.cwiseProduct(mean)).cwiseMax(1e-12).cwiseSqrt();
  }

  EvalSubject subject;
  subject.name = "nearest";
  subject.sample = [library](const std::vector<ClipRequest>& requests) {
    std::vector<Matrix> out;
    for (const auto& r : requests) out.push_back(library->rows(r));
    return out;
  };
  // Retrieved clips joined end to end at the model's rate (no blending: the flag is ignored).
  subject.generate_timeline = [library](const Timeline& timeline, bool) {
    std::vector<Matrix> parts;
    GeneratedMotion m;
    m.fps = kModelFps;
    int total = 0;
    for (const TimelineSegment& seg : timeline.segments) {
      ClipRequest r;
      r.text = seg.text;
      r.frames = std::max(2, int(std::lround(seg.end * kModelFps)) - total);
      parts.push_back(library->rows(r));
      if (total > 0) m.transitions.push_back(total / double(kModelFps));
      total += r.frames;
    }
    Matrix features(total, parts.front().cols());
    int at = 0;
    for (const auto& p : parts) features.middleRows(at, p.rows()) = p, at += int(p.rows());
    DecodedMotion d = decode_features(Skeleton::smplx_neutral(), features, kModelFps);
    m.clip = std::move(d.clip);
    m.positions = forward_kinematics(Skeleton::smplx_neutral(), m.clip);   // as generate() poses its output
    return m;
  };
  return subject;
}

}  // namespace ft
