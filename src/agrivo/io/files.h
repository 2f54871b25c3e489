#pragma once
// Small file-system helpers shared by agrivo's writers.

#include <filesystem>
#include <fstream>

#include "agrivo/core/error.h"

namespace agrivo {

/// Creates the folder and its parents where missing; throws IoError naming it ("cannot create
/// folder: ...") when that fails or the path is not a folder.
void createFolders(const std::filesystem::path& dir);

/// The IoError for a file that could not be opened for writing, saying why where it can: its
/// folder does not exist or is not a folder, the file is a folder, or the system's reason
/// (errno, e.g. "Permission denied"). Call it right after the failed open, with errno cleared
/// before the open (as openForWriting does): a reason left in errno by an earlier call would
/// otherwise be given.
IoError cannotWrite(const std::filesystem::path& file);

/// The file opened for writing (truncated; `mode` adds e.g. std::ios::binary), or cannotWrite's
/// IoError saying why it could not be.
std::ofstream openForWriting(const std::filesystem::path& file, std::ios::openmode mode = {});

}  // namespace agrivo
