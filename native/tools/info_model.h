// `freetalker info model.ftm`: what a FreeTalker model file holds (the engine's describe_model).
// Declared without torch so cmd_info.cc stays torch-free; defined only when the engine is built.
#pragma once

#include <string>

namespace ft::cli {

void info_model(const std::string& path);  // prints to stdout; throws ft::Error for a bad file

}  // namespace ft::cli
