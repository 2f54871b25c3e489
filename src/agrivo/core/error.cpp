#include "agrivo/core/error.h"

#include <fmt/format.h>

#include "agrivo/core/check.h"

namespace agrivo {
namespace {
std::string formatIoMessage(const std::string& file, int line, const std::string& message) {
  if (file.empty()) return message;
  if (line > 0) return fmt::format("{}:{}: {}", file, line, message);
  return fmt::format("{}: {}", file, message);
}
}  // namespace

IoError::IoError(std::string file, int line, const std::string& message)
    : Error(formatIoMessage(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

namespace detail {
void throwCheckFailure(const char* expr, const char* file, int line, const std::string& message) {
  throw CheckError(fmt::format("{}:{}: check failed: {}{}{}", file, line, expr,
                               message.empty() ? "" : ": ", message));
}
}  // namespace detail
}  // namespace agrivo
