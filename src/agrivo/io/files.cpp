#include "agrivo/io/files.h"

#include <string>
#include <system_error>

#include "agrivo/core/error.h"

namespace agrivo {

void createFolders(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw IoError(dir.string(), 0, "cannot create folder: " + (ec ? ec.message() : std::string("not a folder")));
}

}  // namespace agrivo
