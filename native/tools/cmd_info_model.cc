// `freetalker info model.ftm` — only in builds with the libtorch engine (FT_HAVE_ENGINE).
#ifdef FT_HAVE_ENGINE

#include <cstdio>

#include "freetalker/engine/model_file.h"
#include "info_model.h"

namespace ft::cli {

void info_model(const std::string& path) { std::fputs(describe_model(path).c_str(), stdout); }

}  // namespace ft::cli

#endif  // FT_HAVE_ENGINE
