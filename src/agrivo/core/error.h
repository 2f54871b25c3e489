#pragma once
// Typed errors. The library throws these; only the command-line app turns them into
// messages and exit codes. The library never prints and never calls std::exit.

#include <stdexcept>
#include <string>

namespace agrivo {

/// Base of every error agrivo throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failed AGRIVO_CHECK: a programming error (wrong use of the API).
class CheckError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// Bad or missing file content at the I/O boundary. what() reads
/// "<file>:<line>: <message>" (line omitted when 0, file omitted when empty).
class IoError : public Error {
 public:
  IoError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  /// The message without the file and line prefix.
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string message_;
};

/// A value outside its valid range (bad calibration, bad option value, ...).
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

}  // namespace agrivo
