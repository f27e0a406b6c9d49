// BVH files → a training dataset (DESIGN §10), each retargeted to SMPL-X (bvh_retarget.h) after its
// held T-pose / rest-pose frames at either end are cut (bvh_trim.h).
//
//   ft::BvhConvertOptions bvh;                                  // bone map "auto", units "auto", trim "auto"
//   bvh.captions_csv = "../shared/data/cmu/descriptions.csv";
//   ft::convert_bvh({"01_01.bvh", "131_01.bvh"}, bvh, opt);     // opt: ft::ConvertOptions (dataset_writer.h)
//   // notes: "01_01: map cmu, 22 SMPL-X joints mapped, ..., trimmed 1 + 0 frames (0.01 s + 0.00 s) ..."
#pragma once

#include <map>
#include <string>
#include <vector>

#include "freetalker/data/bvh_retarget.h"
#include "freetalker/data/dataset_writer.h"

namespace ft {

struct BvhConvertOptions {
  std::string bone_map = "auto";      // auto (choose_bone_map), a built-in name (BoneMap::builtin_names()) or a map file
  RetargetConfig retarget;
  std::string trim = "auto";          // auto: cut held T-pose / rest-pose frames at the ends (bvh_trim.h); none
  bool positions = false;             // also DIR/positions/<id>.npy: T × 165 joints decoded from the features
  // Captions per file: a CSV whose header names a file column ("file") and a text column
  // ("description" or "caption"), e.g. ../shared/data/cmu/descriptions.csv. Empty = none.
  std::string captions_csv;
  std::string audio_dir;              // where <stem>.wav is looked for besides the BVH's own folder
};

// Each BVH → one clip (id = file stem). Audio: <stem>.wav next to the file or in audio_dir. Source "bvh".
// A note per clip gives the map, mapped joints, units, up axis, map problems (bone_map.h) and the trim.
ConvertSummary convert_bvh(const std::vector<std::string>& files, const BvhConvertOptions& bvh, const ConvertOptions& options);

// A CSV file as rows of header → value (quoted fields and doubled quotes; no newlines inside fields).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path);

}  // namespace ft
