// The pool of idle InferenceModels (model_pool.h).
#include "freetalker/engine/model_pool.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <list>
#include <mutex>
#include <utility>

namespace ft {
namespace {

namespace fs = std::filesystem;

struct Idle {
  std::string key;
  std::unique_ptr<InferenceModel> model;
};

std::mutex& pool_mutex() {
  static auto* m = new std::mutex;  // never destroyed: see pool()
  return *m;
}

// Most recently returned at the back. Never destroyed: idle models are torch modules, and destroying
// them among the static destructors at exit may run after libtorch's own are gone.
std::list<Idle>& pool() {
  static auto* idle = new std::list<Idle>;
  return *idle;
}

// The file as it is now, and the device: a rewritten or replaced file gets another key. A file that
// cannot be read gets none, and InferenceModel::load reports it.
std::string file_key(const std::string& path, const std::string& device) {
  std::error_code error;
  const fs::path canonical = fs::canonical(path, error);
  if (error) return {};
  const auto size = fs::file_size(canonical, error);
  if (error) return {};
  const auto modified = fs::last_write_time(canonical, error);
  if (error) return {};
  return canonical.string() + "|" + std::to_string(size) + "|" +
         std::to_string(modified.time_since_epoch().count()) + "|" + device;
}

}  // namespace

ModelLease::ModelLease(std::unique_ptr<InferenceModel> model, std::string key, bool reused)
    : model_(std::move(model)), key_(std::move(key)), reused_(reused) {}

ModelLease::~ModelLease() {
  if (!model_ || key_.empty()) return;
  const std::lock_guard<std::mutex> lock(pool_mutex());
  pool().push_back({key_, std::move(model_)});
  while (int(pool().size()) > kIdleModels) pool().pop_front();
}

ModelLease lease_model(const std::string& path, const std::string& device) {
  const std::string key = file_key(path, device);
  if (!key.empty()) {
    const std::lock_guard<std::mutex> lock(pool_mutex());
    auto& idle = pool();
    const auto it = std::find_if(idle.rbegin(), idle.rend(), [&](const Idle& i) { return i.key == key; });
    if (it != idle.rend()) {
      std::unique_ptr<InferenceModel> model = std::move(it->model);
      idle.erase(std::next(it).base());
      return ModelLease(std::move(model), key, true);
    }
  }
  return ModelLease(std::make_unique<InferenceModel>(InferenceModel::load(path, device)), key, false);
}

void clear_model_pool() {
  const std::lock_guard<std::mutex> lock(pool_mutex());
  pool().clear();
}

int idle_models() {
  const std::lock_guard<std::mutex> lock(pool_mutex());
  return int(pool().size());
}

}  // namespace ft
