// Where the project's bundled files are: skeletons/, bone_maps/, models/, eval/ under one assets folder.
//
//   ft::assets_dir();          // <repo>/assets, or $FREETALKER_ASSETS when set (the add-on's vendored copy)
//   ft::default_model_path();  // the model generate() reads when none is named
#pragma once

#include <string>

namespace ft {

// Folder holding the project's assets. FREETALKER_ASSETS overrides the build's default.
std::string assets_dir();

// assets/models/default.ftm when it is there, else the tiny random-weight model beside it (a checkout
// without the default model still generates, badly). What generate(), Python and the add-on use when no
// model is named.
std::string default_model_path();

}  // namespace ft
