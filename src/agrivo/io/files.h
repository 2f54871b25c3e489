#pragma once
// Small file-system helpers shared by agrivo's writers.

#include <filesystem>

namespace agrivo {

/// Creates the folder and its parents where missing; throws IoError naming it ("cannot create
/// folder: ...") when that fails or the path is not a folder.
void createFolders(const std::filesystem::path& dir);

}  // namespace agrivo
