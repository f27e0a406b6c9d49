// BEAT2 → a training dataset (DESIGN §10): SMPL-X npz motion, 16 kHz speech, TextGrid transcripts.
//
//   ft::ConvertOptions opt;  opt.output = "data/beat2-20fps";
//   ft::ConvertSummary s = ft::convert_beat2("BEAT2/beat_english_v2.0.0", opt);   // smplxflame_30/ + wave16k/
#pragma once

#include <string>
#include <vector>

#include "freetalker/data/dataset_writer.h"

namespace ft {

// BEAT2: DIR/smplxflame_30/*.npz + DIR/wave16k/*.wav [+ DIR/textgrid/*.TextGrid], or all in DIR
// (flat). Motion is read with read_smplx_npz, brought Y-up (detected), resampled to 20 fps by slerp.
// Each recording's TextGrid "words" tier is written as DIR/transcripts/<id>.txt (not a caption: the
// paper trains BEAT with the null text). Source tag "beat2".
ConvertSummary convert_beat2(const std::string& dir, const ConvertOptions& options);

// The words of a Praat TextGrid's "words" tier in time order (empty intervals dropped).
std::vector<std::string> read_textgrid_words(const std::string& path);

}  // namespace ft
