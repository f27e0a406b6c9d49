// Where the project's bundled files are: skeletons/, bone_maps/, models/, eval/ under one assets folder.
//
//   ft::assets_dir();          // <repo>/assets, or $FREETALKER_ASSETS when set (the add-on's vendored copy)
//   ft::default_model_path();  // the model generate() reads when none is named
//   ft::find_text_encoder_dir("all-MiniLM-L6-v2");   // assets/text_encoders/all-MiniLM-L6-v2, or ""
#pragma once

#include <string>
#include <vector>

namespace ft {

// Folder holding the project's assets. FREETALKER_ASSETS overrides the build's default.
std::string assets_dir();

// assets/models/default.ftm when it is there, else the tiny random-weight model beside it (a checkout
// without the default model still generates, badly). What generate(), Python and the add-on use when no
// model is named.
std::string default_model_path();

// Where a pretrained text encoder named `name` (e.g. "all-MiniLM-L6-v2", installed by ./setup.sh) is
// looked for, in order: $FREETALKER_TEXT_ENCODERS/<name>, <assets_dir()>/text_encoders/<name>, and the
// build's own assets folder when FREETALKER_ASSETS points elsewhere (the add-on's vendored copy).
std::vector<std::string> text_encoder_search_dirs(const std::string& name);
// The first of those holding the encoder (its config.json), or "" when none does.
std::string find_text_encoder_dir(const std::string& name);

}  // namespace ft
