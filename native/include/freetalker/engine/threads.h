// CPU threading for the torch engine: call once before heavy work (training, sampling, benchmarks).
//
//   ft::configure_threads(0);   // all cores for torch's own parallelism, BLAS single-threaded
//   { ft::ThreadCountScope scope(2); ... }   // the same, restoring the caller's count at scope exit
//
// Why: Debian's libtorch calls OpenBLAS (the OpenMP build), and when both torch and OpenBLAS spread
// work over OpenMP threads on a small machine, their threads spin-wait on each other. Measured on a
// 2-core box: 3.5 s per guided sampling step with both threaded, 0.28 s with OpenBLAS at 1 thread.
#pragma once

#include <cstdint>

#include "freetalker/base/seeds.h"  // mix_seed, long declared here

namespace ft {

// The machine's hardware threads (at least 1).
int hardware_threads();

// threads ≤ 0 means all hardware threads; more than the machine has are capped at hardware_threads()
// (extra threads only spin against each other: --threads 10000 took 104 s for a 1.3-s generation).
// Returns the number of torch threads set.
int configure_threads(int threads);

// configure_threads for a scope: the intra-op thread count is process-wide, so long calls (training,
// generate) restore the caller's when they end — Python and the add-on run other work in the process.
class ThreadCountScope {
 public:
  explicit ThreadCountScope(int threads);
  ~ThreadCountScope();
  int used() const { return used_; }   // what configure_threads set
  ThreadCountScope(const ThreadCountScope&) = delete;
  ThreadCountScope& operator=(const ThreadCountScope&) = delete;

 private:
  int previous_;
  int used_;
};

}  // namespace ft
