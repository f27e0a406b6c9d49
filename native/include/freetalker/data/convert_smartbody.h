// SmartBody motions (.skm on a .sk or .bvh skeleton, io/smartbody.h) → a training dataset, each
// retargeted to SMPL-X at 20 fps by the BVH retargeter (bvh_retarget.h) and captioned from its name
// (source_labels.h).
//
//   ft::SmartBodyConvertOptions sb;                     // bone map "auto", units "auto"
//   sb.positions = true;                                // also positions/<id>.npy for contact sheets
//   ft::ConvertSummary s = ft::convert_smartbody({"../shared/data/smartbody"}, sb, opt);  // opt: ConvertOptions
//
// Inputs are .skm files or folders (searched recursively for *.skm); .sk / .bvh files among them are
// skeletons offered to every motion. A motion's skeleton: the given ones, else the .sk / .bvh files in
// its own folder and in ../skeletons/ beside it (the behaviour-set layout SET/motions/*.skm +
// SET/skeletons/*.sk); of these the one that has the most of the motion's joints, ties broken by the
// file stem starting with the motion's character ("ChrBrad" of ChrBrad@…). Joints the motion names
// but the skeleton lacks are skipped with a note.
//
// Clip ids are SET_NAME (SET = the folder above motions/, so Gestures/ and Gestures2/ versions of a
// clip do not collide); both versions are one recording for the 8:1:1 split (CHARACTER@… name), so
// near-duplicate takes never straddle train and test. Captions: one natural phrasing per clip naming
// the hand ("a person points to the left with the left hand"); the raw name goes to labels.json.
#pragma once

#include <string>
#include <vector>

#include "freetalker/data/bvh_retarget.h"
#include "freetalker/data/dataset_writer.h"

namespace ft {

struct SmartBodyConvertOptions {
  // auto: the best built-in map (choose_bone_map): "smartbody" for the ICT .sk skeletons,
  // "perception_neuron" for PNGestures' BVH; or a built-in name, or a map file.
  std::string bone_map = "auto";
  RetargetConfig retarget;            // fps 20: the 30 and 24 fps sources are resampled by slerp
  std::vector<std::string> skeletons; // .sk / .bvh files used instead of the search above
  // Captions per file overriding the name-based ones: a CSV with a 'file' column (the .skm's stem)
  // and a 'description' or 'caption' column (convert_bvh.h's read_csv).
  std::string captions_csv;
  bool positions = false;             // also DIR/positions/<id>.npy: T × 165 joints decoded from the features
};

// Source tag "smartbody". labels.json is written (merged with --append) after the dataset is in place.
ConvertSummary convert_smartbody(const std::vector<std::string>& files_or_dirs, const SmartBodyConvertOptions& smartbody,
                                 const ConvertOptions& options);

}  // namespace ft
