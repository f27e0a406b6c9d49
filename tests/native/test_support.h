// Helpers shared by the native tests: paths to real data and a scratch folder per test.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "freetalker/base/error.h"

namespace ft_test {

inline std::string shared_path(const std::string& rel) { return std::string(FT_SHARED_DIR) + "/" + rel; }
inline std::string test_data_path(const std::string& rel) { return std::string(FT_TEST_DATA_DIR) + "/" + rel; }

// A fresh empty folder for the running test, removed at the start of the next run.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / "freetalker-tests" /
             (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Runs `call` and expects an ft::Error whose message contains `needle` (a file name, field, shape…).
template <typename F>
void expect_error(F call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "no ft::Error; expected one mentioning '" << needle << "'";
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace ft_test
