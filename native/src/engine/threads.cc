#include "freetalker/engine/threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <thread>

namespace ft {
namespace {

// Looked up at run time so builds against another BLAS (or none) still link and run.
using SetThreads = void (*)(int);
using GetThreads = int (*)();
SetThreads blas_set_threads() { return reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")); }
GetThreads blas_get_threads() { return reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads")); }

}  // namespace

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int configure_threads(int threads) {
  if (threads <= 0 || threads > hardware_threads()) threads = hardware_threads();
  if (const SetThreads set_blas = blas_set_threads()) {
    set_blas(threads);      // the GEMMs, most of the work, get the cores …
    at::set_num_threads(1); // … and ATen's pool stays out of their way (threads.h: why and what it measured)
  } else {
    at::set_num_threads(threads);  // another BLAS (MKL) or none: ATen's own pool does the spreading
  }
  return threads;
}

ThreadCountScope::ThreadCountScope(int threads)
    : previous_(at::get_num_threads()),
      previous_blas_(blas_get_threads() ? blas_get_threads()() : 0),
      used_(configure_threads(threads)) {}

ThreadCountScope::~ThreadCountScope() {
  at::set_num_threads(previous_);
  if (previous_blas_ > 0) blas_set_threads()(previous_blas_);
}

}  // namespace ft
