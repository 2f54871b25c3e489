#include "agrivo/io/files.h"

#include <cerrno>
#include <cstring>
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

IoError cannotWrite(const std::filesystem::path& file) {
  const int err = errno;  // before any other call can change it
  std::error_code ec;
  const std::filesystem::path dir = file.parent_path();
  std::string why;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    why = dir.string() + (std::filesystem::exists(dir, ec) ? " is not a folder" : ": no such folder");
  else if (std::filesystem::is_directory(file, ec))
    why = "it is a folder";
  else if (err != 0)
    why = std::strerror(err);
  return IoError(file.string(), 0, why.empty() ? "cannot open file for writing" : "cannot open file for writing: " + why);
}

std::ofstream openForWriting(const std::filesystem::path& file, std::ios::openmode mode) {
  errno = 0;  // (so that cannotWrite gives no reason left by an earlier call)
  std::ofstream out(file, mode | std::ios::out | std::ios::trunc);
  if (!out) throw cannotWrite(file);
  return out;
}

}  // namespace agrivo
