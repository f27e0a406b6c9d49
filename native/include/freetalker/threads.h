// CPU threading for the torch engine: call once before heavy work (training, sampling, benchmarks).
//
//   ft::configure_threads(0);   // all cores for torch's own parallelism, BLAS single-threaded
//
// Why: Debian's libtorch calls OpenBLAS (the OpenMP build), and when both torch and OpenBLAS spread
// work over OpenMP threads on a small machine, their threads spin-wait on each other. Measured on a
// 2-core box: 3.5 s per guided sampling step with both threaded, 0.28 s with OpenBLAS at 1 thread.
#pragma once

namespace ft {

// threads ≤ 0 means all hardware threads. Returns the number of torch threads set.
int configure_threads(int threads);

}  // namespace ft
