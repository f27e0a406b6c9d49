// CPU threading for the torch engine: call once before heavy work (training, sampling, benchmarks).
//
//   ft::configure_threads(0);   // all cores for OpenBLAS's GEMMs, ATen's own pool single-threaded
//   { ft::ThreadCountScope scope(2); ... }   // the same, restoring the caller's counts at scope exit
//
// Why: Debian's libtorch calls OpenBLAS (the pthread build, which its libblas.so.3 alternative picks),
// and when both torch's OpenMP pool and OpenBLAS's threads spread work on a small machine, they
// spin-wait on each other (measured on a
// 2-core box: 3.5 s per guided sampling step with both threaded, 0.28 s with one of them at 1). Which
// one gets the cores matters too: the GEMMs are most of the work, and ATen's pool does not reach
// inside them. On 2 cores (`freetalker bench generate`, demo layout, 20 DDIM steps, the shipped model):
// ATen 2 / OpenBLAS 1 took 3.0 s, no faster than 1 thread (3.2 s); ATen 1 / OpenBLAS 2 takes 2.4 s.
// Without OpenBLAS (another BLAS, or none) ATen's pool gets the cores.
#pragma once

#include <cstdint>
#include <functional>

#include "freetalker/base/seeds.h"  // mix_seed, long declared here

namespace ft {

// The machine's hardware threads (at least 1).
int hardware_threads();

// threads ≤ 0 means all hardware threads; more than the machine has are capped at hardware_threads()
// (extra threads only spin against each other: --threads 10000 took 104 s for a 1.3-s generation).
// Returns the number of torch threads set.
int configure_threads(int threads);

// What the last configure_threads (or the end of a ThreadCountScope) set; 1 before any call. Sampling
// splits a batch's rows over this many cores (run_row_parts below).
int configured_threads();

// Inference split by rows (issue 20): one forward over B rows runs as row_parts(B) forwards at once, a
// contiguous slice of rows each on its own core, in the caller's grad and inference mode. Meanwhile
// OpenBLAS runs single-threaded, so each slice's GEMMs stay on its core: on 2 cores this keeps both busy
// through the attention, norms and activations, which ATen's single-threaded pool runs on one.
//
//   std::vector<torch::Tensor> out(ft::row_parts(rows));
//   ft::run_row_parts(rows, [&](int part, int64_t from, int64_t count) { out[part] = f(from, count); });
//
// A part's exception is rethrown once every part has finished.
int row_parts(int64_t rows);  // min(rows, configured_threads()), at least 1
void run_row_parts(int64_t rows, const std::function<void(int part, int64_t from, int64_t count)>& part);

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
  int previous_blas_;  // 0: no OpenBLAS to restore
  int previous_configured_;
  int used_;
};

}  // namespace ft
