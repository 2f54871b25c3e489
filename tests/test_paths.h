#pragma once
// Paths the tests use: real data in ../shared/data (read-only, never copied into the repo),
// the source tree, and a scratch folder inside the build tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace agrivo::test {
inline std::filesystem::path sharedData() { return AGRIVO_SHARED_DATA_DIR; }
inline std::filesystem::path sourceDir() { return AGRIVO_SOURCE_DIR; }
/// A fresh, empty scratch folder: <build>/test_tmp/<name>/<Suite.Test>. The test's own name
/// keeps tests that CTest runs in parallel (one process each) out of each other's way.
inline std::filesystem::path scratchDir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(AGRIVO_TEST_TMP_DIR) / name;
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    p /= std::string(info->test_suite_name()) + "." + info->name();
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}
}  // namespace agrivo::test
