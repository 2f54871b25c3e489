#pragma once
// Paths the tests use: real data in ../shared/data (read-only, never copied into the repo),
// the source tree, and a scratch folder inside the build tree.
#include <filesystem>
#include <string>

namespace agrivo::test {
inline std::filesystem::path sharedData() { return AGRIVO_SHARED_DATA_DIR; }
inline std::filesystem::path sourceDir() { return AGRIVO_SOURCE_DIR; }
/// A fresh, empty scratch folder named after the test.
inline std::filesystem::path scratchDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(AGRIVO_TEST_TMP_DIR) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}
}  // namespace agrivo::test
