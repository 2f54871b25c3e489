#pragma once
// Argument handling shared by the evaluation tools (eval_mono_ground, eval_stereo_down).
#include <cstdio>
#include <optional>
#include <string>

namespace agrivo::bench {

/// For an argument a tool did not recognise as one of its options: -h / --help prints usage
/// (exit code 0), any other "--" argument is reported as unknown (exit code 2); nullopt for
/// anything else (a scenario name or file).
inline std::optional<int> helpOrUnknownOption(const std::string& arg, const char* program, const char* usage) {
  if (arg == "-h" || arg == "--help") {
    std::fputs(usage, stdout);
    return 0;
  }
  if (arg.rfind("--", 0) == 0) {
    std::fprintf(stderr, "%s: unknown option '%s' (see --help)\n", program, arg.c_str());
    return 2;
  }
  return std::nullopt;
}

}  // namespace agrivo::bench
