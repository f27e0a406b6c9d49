// ASF/AMC motions (HDM05, CMU's original format; io/asf_amc.h) → a training dataset, each retargeted
// to SMPL-X at 20 fps by the BVH retargeter (bvh_retarget.h).
//
//   ft::AsfConvertOptions asf;                          // bone map "auto" (→ asf), 120 fps sources
//   ft::ConvertSummary s = ft::convert_asf({"../shared/data/hdm05"}, asf, opt);   // opt: ConvertOptions
//
// Inputs are .amc files or folders (searched recursively for *.amc); .asf files among them are the
// skeletons to choose from, else those beside each AMC, in ../asf/ beside its folder and in that
// folder's parent. An AMC takes the skeleton whose stem is the longest prefix of its own followed by
// '_' (HDM_bd.asf for HDM_bd_squat1Reps_001_120.amc, 01.asf for CMU's 01_05.amc), or the only one.
//
// Frame rate: the `_120` suffix of HDM05 names, else `fps` (AMC files do not store one; HDM05 and CMU
// record at 120 fps); resampled to 20 fps by slerp. Captions: HDM05 class names as natural phrasings
// ("squat1Reps" → "a person does one squat", source_labels.h), the raw class to labels.json; files
// not named the HDM05 way get the CSV's captions, or none (--caption sets a default).
#pragma once

#include <string>
#include <vector>

#include "freetalker/data/bvh_retarget.h"
#include "freetalker/data/dataset_writer.h"

namespace ft {

struct AsfConvertOptions {
  std::string bone_map = "auto";      // auto (best built-in: asf for CMU/HDM05 names), a built-in name or a map file
  RetargetConfig retarget;            // units "auto" means metres here: the reader converts the ASF's units
  std::vector<std::string> skeletons; // .asf files used instead of the search above
  double fps = 120.0;                 // frame rate of AMC files whose name does not give one
  std::string captions_csv;           // 'file' (AMC stem) + 'description' or 'caption' columns; overrides
  bool positions = false;             // also DIR/positions/<id>.npy: T × 165 joints decoded from the features
};

// Source tag "asf" (pass --source hdm05 to tag the HDM05 clips). labels.json as convert_smartbody.h.
ConvertSummary convert_asf(const std::vector<std::string>& files_or_dirs, const AsfConvertOptions& asf, const ConvertOptions& options);

}  // namespace ft
