#include "freetalker/base/assets.h"

#include <cstdlib>
#include <filesystem>

namespace ft {

std::string assets_dir() {
  if (const char* env = std::getenv("FREETALKER_ASSETS"); env && *env) return env;
  return FT_DEFAULT_ASSETS_DIR;
}

std::string default_model_path() {
  const std::filesystem::path models = std::filesystem::path(assets_dir()) / "models";
  if (std::filesystem::exists(models / "default.ftm")) return (models / "default.ftm").string();
  return (models / "tiny-random.ftm").string();
}

}  // namespace ft
