#pragma once
// Time stamps: int64 nanoseconds everywhere inside agrivo (the convention of EuRoC/ASL
// and basalt's t_ns). Seconds as double appear only in file formats (TUM) and printing.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace agrivo {

using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;

/// Seconds (double) to nanoseconds, rounded to the nearest ns.
TimeNs secondsToNs(double seconds);
/// Nanoseconds to seconds (double; loses precision below ~100 ns for epoch stamps).
double nsToSeconds(TimeNs t_ns);

/// "1403715273.262142976": seconds with all nine nanosecond digits, exact.
std::string formatSecondsNs(TimeNs t_ns);

/// Parses a decimal seconds string ("1403715273.262142976", "12.5", "1e-3") to ns
/// exactly where it has at most 9 fractional digits and no exponent; otherwise via double.
/// Returns nullopt when the text is not a finite number.
std::optional<TimeNs> parseSecondsToNs(std::string_view text);

}  // namespace agrivo
