// configure_threads / ThreadCountScope: the cores go to OpenBLAS (when it is the BLAS), ATen's pool
// stays at one thread, more threads than cores are capped, and a scope gives the caller's counts back.
#include "freetalker/engine/threads.h"

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <stdexcept>
#include <vector>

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

TEST(Threads, RowPartsCoverEveryRowOnceInTheCallersGradModeAndGiveTheBlasBack) {
  const ft::ThreadCountScope scope(2);
  if (ft::hardware_threads() < 2) GTEST_SKIP() << "one core: nothing to split";
  EXPECT_EQ(ft::row_parts(1), 1);
  EXPECT_EQ(ft::row_parts(7), 2);
  const int blas_before = blas_threads();
  std::vector<int> owner(7, -1);
  std::vector<int> grad_seen(2, -1), blas_seen(2, -2);
  {
    torch::NoGradGuard no_grad;
    ft::run_row_parts(7, [&](int part, int64_t from, int64_t count) {
      for (int64_t r = from; r < from + count; ++r) owner[r] = part;
      grad_seen[part] = torch::GradMode::is_enabled() ? 1 : 0;
      blas_seen[part] = blas_threads();
    });
  }
  EXPECT_EQ(owner, (std::vector<int>{0, 0, 0, 1, 1, 1, 1}));  // contiguous slices, every row once
  EXPECT_EQ(grad_seen, (std::vector<int>{0, 0}));             // no-grad reached both threads
  if (blas_before >= 0) {
    EXPECT_EQ(blas_seen, (std::vector<int>{1, 1}));  // each slice's GEMMs on its own core …
    EXPECT_EQ(blas_threads(), blas_before);          // … and the BLAS gets its threads back
  }
}

TEST(Threads, AnExceptionInOneRowPartReachesTheCallerAfterAllParts) {
  const ft::ThreadCountScope scope(2);
  if (ft::hardware_threads() < 2) GTEST_SKIP() << "one core: nothing to split";
  const int blas_before = blas_threads();
  std::vector<int> finished(2, 0);
  EXPECT_THROW(ft::run_row_parts(4,
                                 [&](int part, int64_t, int64_t) {
                                   if (part == 1) throw std::runtime_error("slice failed");
                                   finished[part] = 1;
                                 }),
               std::runtime_error);
  EXPECT_EQ(finished[0], 1);
  EXPECT_EQ(blas_threads(), blas_before);
}

TEST(Threads, AScopeSetsAndRestoresTheCountSamplingSplitsOver) {
  const int before = ft::configured_threads();
  {
    const ft::ThreadCountScope scope(2);
    EXPECT_EQ(ft::configured_threads(), std::min(2, ft::hardware_threads()));
  }
  EXPECT_EQ(ft::configured_threads(), before);
}
