// AMASS SMPL-X npz → a training dataset (DESIGN §10), cut and captioned by HumanML3D's index.
//
//   ft::AmassConvertOptions amass{"index.csv", "texts"};
//   ft::convert_amass("AMASS", amass, opt);                     // opt: ft::ConvertOptions (dataset_writer.h)
#pragma once

#include <string>

#include "freetalker/data/dataset_writer.h"

namespace ft {

struct AmassConvertOptions {
  // HumanML3D's index.csv (source_path, start_frame, end_frame, new_name). Empty = every *.npz under
  // DIR becomes one whole clip without captions.
  std::string index_csv;
  std::string texts_dir;              // HumanML3D texts/: <new_name>.txt lines "caption#tokens#from#to"
  // HumanML3D's head trims before its ranges apply (raw_pose_processing: Eyes_Japan_Dataset and
  // MPI_HDM05 −3 s, TotalCapture and MPI_Limits −1 s, Transitions_mocap −0.5 s). The official
  // FreeTalker pipeline forgets them, so its text and motion spans of those sets disagree.
  bool humanml3d_trims = true;
};

// AMASS SMPL-X npz (Z-up, any fps; up axis detected) → 20 fps clips. With an index, each row whose
// AMASS file exists under DIR gives a clip (id = new_name) cut to [start, end) at 20 fps after the
// trims; captions whose from/to tags are set give their own sub-clip "<new_name>_<k>". An index row's
// ./pose_data/<set>/<path>_poses.npy is looked for as <set>/<path>_stageii.npz (AMASS SMPL-X),
// <path>_poses.npz, the SMPL-X release's set names (BMLrub, HDM05, MoSh, SSM, Transitions,
// PosePrior, DFaust) and spaces as '_'. humanact12 rows are skipped (not AMASS). SMPL+H files
// (poses T×156) are read with their hands moved to SMPL-X's hand joints. Splits are by AMASS file.
// Source tag "amass".
ConvertSummary convert_amass(const std::string& dir, const AmassConvertOptions& amass, const ConvertOptions& options);

}  // namespace ft
