#include "freetalker/engine/threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <thread>

namespace ft {

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int configure_threads(int threads) {
  if (threads <= 0 || threads > hardware_threads()) threads = hardware_threads();
  at::set_num_threads(threads);
  // Looked up at run time so builds against another BLAS (or none) still link and run.
  using SetThreads = void (*)(int);
  if (auto set_blas_threads = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set_blas_threads(1);
  return threads;
}

ThreadCountScope::ThreadCountScope(int threads) : previous_(at::get_num_threads()), used_(configure_threads(threads)) {}
ThreadCountScope::~ThreadCountScope() { at::set_num_threads(previous_); }

}  // namespace ft
