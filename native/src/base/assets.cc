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

std::vector<std::string> text_encoder_search_dirs(const std::string& name) {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("FREETALKER_TEXT_ENCODERS"); env && *env)
    dirs.push_back((std::filesystem::path(env) / name).string());
  dirs.push_back((std::filesystem::path(assets_dir()) / "text_encoders" / name).string());
  const std::string built = (std::filesystem::path(FT_DEFAULT_ASSETS_DIR) / "text_encoders" / name).string();
  if (built != dirs.back()) dirs.push_back(built);
  return dirs;
}

std::string find_text_encoder_dir(const std::string& name) {
  for (const std::string& dir : text_encoder_search_dirs(name))
    if (std::filesystem::exists(std::filesystem::path(dir) / "config.json")) return dir;
  return "";
}

}  // namespace ft
