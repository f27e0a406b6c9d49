// BVH files → a training dataset (DESIGN §10), each retargeted to SMPL-X (bvh_retarget.h).
//
//   ft::BvhConvertOptions bvh;                                  // bone map "auto", units "auto"
//   bvh.captions_csv = "../shared/data/cmu/descriptions.csv";
//   ft::convert_bvh({"01_01.bvh", "131_01.bvh"}, bvh, opt);     // opt: ft::ConvertOptions (dataset_writer.h)
#pragma once

#include <map>
#include <string>
#include <vector>

#include "freetalker/data/bvh_retarget.h"
#include "freetalker/data/dataset_writer.h"

namespace ft {

struct BvhConvertOptions {
  std::string bone_map = "auto";      // auto (best built-in), a built-in name (beat, cmu, mixamo, smplx) or a map file
  RetargetConfig retarget;
  // Captions per file: a CSV whose header names a file column ("file") and a text column
  // ("description" or "caption"), e.g. ../shared/data/cmu/descriptions.csv. Empty = none.
  std::string captions_csv;
  std::string audio_dir;              // where <stem>.wav is looked for besides the BVH's own folder
};

// Each BVH → one clip (id = file stem). Audio: <stem>.wav next to the file or in audio_dir. Source "bvh".
ConvertSummary convert_bvh(const std::vector<std::string>& files, const BvhConvertOptions& bvh, const ConvertOptions& options);

// A CSV file as rows of header → value (quoted fields and doubled quotes; no newlines inside fields).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path);

}  // namespace ft
