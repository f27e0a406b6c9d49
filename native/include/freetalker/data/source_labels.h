// Captions from the labels that motion sources put in their file names, and the sidecars the
// converters write beside a dataset once it is in place: labels.json, which keeps each clip's raw
// label (the dataset format has captions but no label field), and positions/<id>.npy.
//
//   ft::SourceLabel a = ft::smartbody_label("ChrBrad@Idle01_IndicateLeftLf01");
//   // a.gesture "IndicateLeft", a.hand "left", a.caption "a person points to the left with the left hand"
//   ft::SourceLabel b = ft::hdm05_label("HDM_bd_jumpingJack1Reps_001_120");
//   // b.gesture "jumpingJack1Reps", b.caption "a person does one jumping jack"
//   ft::write_clip_labels("data/train", {{"ChrBrad_Idle01_IndicateLeftLf01", "smartbody", a.raw, a.caption,
//                                          "Gestures/motions/ChrBrad@Idle01_IndicateLeftLf01.skm"}}, /*merge=*/true);
//
// SmartBody names (USC ICT sets): CHARACTER@BASEPOSE[_GESTURE[HAND]][TAKE], HAND = Lf / Rt / Bt / Both
// (left, right, both hands), e.g. ChrGarza@IdleStand01_NegateLeftMidRt01; a name without a gesture
// is the base pose itself (idle). "Rt" in ToWalk01_Turn180Rt is the turn's direction, not a hand.
// PNGestures: GESTURE[_intense][TAKE] (pointleft_intense2), no hand. HDM05: HDM_ACTOR_CLASS_TAKE_FPS.
// Every gesture and class in ../shared/data has a hand-written phrasing (known = true); other
// names fall back to their words ("a person makes a <words> gesture").
//
// labels.json: {"format": "freetalker-clip-labels", "version": 1,
//               "clips": [{"id", "source", "action": raw label, "caption", "file"}]}, "action" so
// tools/render_contact_sheet.py titles its rows with the raw label. The trainer never reads it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/data/dataset_writer.h"

namespace ft {

struct SourceLabel {
  std::string raw;          // as in the file name: "ChrBrad@Idle01_IndicateLeftLf01", "jumpingJack1Reps"
  std::string gesture;      // without character, base pose, hand and take: "IndicateLeft"
  std::string hand;         // "left", "right", "both", or "" when the name does not say (as captioned)
  bool hand_corrected = false;  // the name said the other hand (see moving_hand)
  bool hand_from_motion = false;  // the name said none; `hand` is the one that moves
  std::string caption;      // "a person points to the left with the left hand"
  bool known = false;       // the phrasing came from the table, not from the name's words
};

// `moving_hand` ("left", "right" or "both", measured on the motion; "" = unclear) fills in the hand
// where the name gives none (PNGestures, DeicticLeft, ...) and overrides a single hand the name gets
// wrong: four ICT clips name the other hand than the one that moves (Gestures'
// ChrBrad@Idle01_ReceiveLf01 moves the right one). The raw label stays as it is.
SourceLabel smartbody_label(const std::string& motion_name, const std::string& moving_hand = "");
// A file stem HDM_<actor>_<class>_<take>_<fps> or a bare class name.
SourceLabel hdm05_label(const std::string& name);

// Captions per file stem from a CSV with a 'file' column and a 'description' or 'caption' column
// (the rule `convert bvh --captions` follows); empty path = none. Throws ft::Error naming the file.
std::map<std::string, std::vector<std::string>> captions_by_stem(const std::string& csv_path);

struct ClipLabel {
  std::string id, source, label, caption, file;
};

// DIR/positions/<id>.npy (float32, T × 165 world joints, Y up) for tools/render_contact_sheet.py, for
// the clips the run wrote (`summary.plausibility` lists them; a clip refused under --strict gets none).
void write_clip_positions(const std::string& dataset_dir, const std::map<std::string, Matrix>& positions,
                          const ConvertSummary& summary);

// Writes DIR/labels.json atomically. merge: entries of an existing labels.json whose id is not
// among `labels` are kept (an --append run); otherwise the file holds exactly `labels`.
void write_clip_labels(const std::string& dataset_dir, const std::vector<ClipLabel>& labels, bool merge);

}  // namespace ft
