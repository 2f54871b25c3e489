#pragma once
// Runs the agrivo binary with arguments and captures exit code, stdout and stderr.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "test_paths.h"

namespace agrivo::test {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string readAll(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A path in single quotes, for runCli's arguments (paths without a quote of their own).
inline std::string quoted(const std::filesystem::path& p) {
  std::string s(1, '\'');  // built step by step: g++ 12's -Wrestrict misfires on "'" + s + "'"
  s += p.string();
  s += '\'';
  return s;
}

/// args is appended to the program path as is (quote paths yourself: quoted()).
inline CliResult runCli(const std::string& args) {
  static int counter = 0;
  const auto dir = std::filesystem::path(AGRIVO_TEST_TMP_DIR) / "cli_runs";
  std::filesystem::create_directories(dir);
  const std::string stem = (dir / ("run" + std::to_string(::getpid()) + "_" + std::to_string(counter++))).string();
  const std::string cmd = std::string("'") + AGRIVO_CLI_PATH + "' " + args + " >'" + stem + ".out' 2>'" + stem + ".err' </dev/null";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = readAll(stem + ".out");
  r.err = readAll(stem + ".err");
  return r;
}

}  // namespace agrivo::test
