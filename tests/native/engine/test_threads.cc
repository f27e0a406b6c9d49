// configure_threads / ThreadCountScope: the cores go to OpenBLAS (when it is the BLAS), ATen's pool
// stays at one thread, more threads than cores are capped, and a scope gives the caller's counts back.
#include "freetalker/engine/threads.h"

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

namespace {

int blas_threads() {
  using GetThreads = int (*)();
  const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return get ? get() : -1;
}

}  // namespace

TEST(Threads, TheCoresGoToTheBlasAndScopesRestoreTheCallersCounts) {
  at::set_num_threads(1);
  const int blas_before = blas_threads();
  {
    const ft::ThreadCountScope scope(10000);
    EXPECT_EQ(scope.used(), ft::hardware_threads());  // capped at the machine's cores
    if (blas_before >= 0) {
      EXPECT_EQ(blas_threads(), ft::hardware_threads());
      EXPECT_EQ(at::get_num_threads(), 1);
    } else {
      EXPECT_EQ(at::get_num_threads(), ft::hardware_threads());
    }
  }
  EXPECT_EQ(at::get_num_threads(), 1);
  EXPECT_EQ(blas_threads(), blas_before);
}
