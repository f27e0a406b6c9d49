#include "freetalker/threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <thread>

namespace ft {

int configure_threads(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(threads);
  // Looked up at run time so builds against another BLAS (or none) still link and run.
  using SetThreads = void (*)(int);
  if (auto set_blas_threads = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set_blas_threads(1);
  return threads;
}

ThreadCountScope::ThreadCountScope(int threads) : previous_(at::get_num_threads()) { configure_threads(threads); }
ThreadCountScope::~ThreadCountScope() { at::set_num_threads(previous_); }

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace ft
