#pragma once
// Programmer-error checks. A failed check is a bug in the caller, not bad input:
// it throws agrivo::CheckError (never aborts, so a long run can still save its output).
// Expected failures use status values or std::optional; bad files use agrivo::IoError.

#include <sstream>
#include <string>

#include "agrivo/core/error.h"

namespace agrivo::detail {
[[noreturn]] void throwCheckFailure(const char* expr, const char* file, int line,
                                    const std::string& message);
}  // namespace agrivo::detail

/// AGRIVO_CHECK(cond, "message " << value): throws agrivo::CheckError when cond is false.
#define AGRIVO_CHECK(cond, msg)                                                  \
  do {                                                                           \
    if (!(cond)) {                                                               \
      std::ostringstream agrivo_check_os_;                                       \
      agrivo_check_os_ << msg;                                                   \
      ::agrivo::detail::throwCheckFailure(#cond, __FILE__, __LINE__,             \
                                          agrivo_check_os_.str());               \
    }                                                                            \
  } while (false)
