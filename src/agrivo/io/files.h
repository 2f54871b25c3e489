#pragma once
// Small file-system helpers shared by agrivo's writers.

#include <filesystem>

#include "agrivo/core/error.h"

namespace agrivo {

/// Creates the folder and its parents where missing; throws IoError naming it ("cannot create
/// folder: ...") when that fails or the path is not a folder.
void createFolders(const std::filesystem::path& dir);

/// The IoError for a file that could not be opened for writing, saying why where it can: its
/// folder does not exist or is not a folder, the file is a folder, or the system's reason
/// (errno, e.g. "Permission denied"). Call it right after the failed open.
IoError cannotWrite(const std::filesystem::path& file);

}  // namespace agrivo
