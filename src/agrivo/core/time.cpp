#include "agrivo/core/time.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>

namespace agrivo {

TimeNs secondsToNs(double seconds) { return static_cast<TimeNs>(std::llround(seconds * 1e9)); }

double nsToSeconds(TimeNs t_ns) {
  // Split to keep precision: whole seconds + fraction.
  const TimeNs whole = t_ns / kNsPerSecond;
  const TimeNs frac = t_ns % kNsPerSecond;
  return static_cast<double>(whole) + static_cast<double>(frac) * 1e-9;
}

std::string formatSecondsNs(TimeNs t_ns) {
  const bool negative = t_ns < 0;
  // Avoid overflow on INT64_MIN by working in unsigned.
  const std::uint64_t mag = negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1u
                                     : static_cast<std::uint64_t>(t_ns);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", mag / 1'000'000'000ull,
                     mag % 1'000'000'000ull);
}

std::optional<TimeNs> parseSecondsToNs(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  if (text.empty()) return std::nullopt;

  // Exact path: [-]digits[.digits{0,9}]
  std::string_view s = text;
  bool negative = false;
  if (s.front() == '-' || s.front() == '+') {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  const auto dot = s.find('.');
  const std::string_view int_part = s.substr(0, dot);
  const std::string_view frac_part = dot == std::string_view::npos ? std::string_view{} : s.substr(dot + 1);
  auto all_digits = [](std::string_view v) {
    for (char c : v)
      if (c < '0' || c > '9') return false;
    return true;
  };
  if (!s.empty() && all_digits(int_part) && all_digits(frac_part) && frac_part.size() <= 9 &&
      int_part.size() <= 10 && !(int_part.empty() && frac_part.empty())) {
    TimeNs whole = 0;
    if (!int_part.empty()) std::from_chars(int_part.data(), int_part.data() + int_part.size(), whole);
    TimeNs frac = 0;
    if (!frac_part.empty()) {
      std::from_chars(frac_part.data(), frac_part.data() + frac_part.size(), frac);
      for (std::size_t i = frac_part.size(); i < 9; ++i) frac *= 10;
    }
    const TimeNs v = whole * kNsPerSecond + frac;
    return negative ? -v : v;
  }
  // General path (exponents, long fractions).
  const std::string copy(text);
  char* end = nullptr;
  const double v = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size() || !std::isfinite(v) || std::fabs(v) > 9.2e9) return std::nullopt;
  return secondsToNs(v);
}

}  // namespace agrivo
