#include "freetalker/engine/threads.h"

#include <ATen/ThreadLocalState.h>
#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace ft {
namespace {

// Looked up at run time so builds against another BLAS (or none) still link and run.
using SetThreads = void (*)(int);
using GetThreads = int (*)();
// Looked up once: sampling switches the BLAS's threads around every forward.
SetThreads blas_set_threads() {
  static const auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return set;
}
GetThreads blas_get_threads() {
  static const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return get;
}

std::atomic<int> configured{1};

}  // namespace

int configured_threads() { return configured.load(); }

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int configure_threads(int threads) {
  if (threads <= 0 || threads > hardware_threads()) threads = hardware_threads();
  if (const SetThreads set_blas = blas_set_threads()) {
    set_blas(threads);      // the GEMMs, most of the work, get the cores …
    at::set_num_threads(1); // … and ATen's pool stays out of their way (threads.h: why and what it measured)
  } else {
    at::set_num_threads(threads);  // another BLAS (MKL) or none: ATen's own pool does the spreading
  }
  configured.store(threads);
  return threads;
}

ThreadCountScope::ThreadCountScope(int threads)
    : previous_(at::get_num_threads()),
      previous_blas_(blas_get_threads() ? blas_get_threads()() : 0),
      previous_configured_(configured_threads()),
      used_(configure_threads(threads)) {}

ThreadCountScope::~ThreadCountScope() {
  at::set_num_threads(previous_);
  if (previous_blas_ > 0) blas_set_threads()(previous_blas_);
  configured.store(previous_configured_);
}

int row_parts(int64_t rows) {
  return static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(rows, configured_threads())));
}

void run_row_parts(int64_t rows, const std::function<void(int part, int64_t from, int64_t count)>& part) {
  const int parts = row_parts(rows);
  const auto slice = [&](int p) {
    const int64_t from = rows * p / parts, to = rows * (p + 1) / parts;
    part(p, from, to - from);
  };
  if (parts == 1) return slice(0);
#ifdef _OPENMP
  const SetThreads set_blas = blas_set_threads();
  const int blas_before = set_blas ? blas_get_threads()() : 0;
  if (set_blas) set_blas(1);
  const at::ThreadLocalState caller;  // grad mode and inference mode are thread-local
  std::vector<std::exception_ptr> errors(parts);
  // OpenMP, not std::thread: inside a parallel region ATen's own parallel_for runs inline, where a plain
  // thread would start another team of ATen threads per op.
#pragma omp parallel for num_threads(parts) schedule(static, 1)
  for (int p = 0; p < parts; ++p) {
    try {
      const at::ThreadLocalStateGuard state(caller);
      slice(p);
    } catch (...) {
      errors[p] = std::current_exception();
    }
  }
  if (set_blas) set_blas(blas_before);
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
#else
  for (int p = 0; p < parts; ++p) slice(p);  // no OpenMP: one after another
#endif
}

}  // namespace ft
