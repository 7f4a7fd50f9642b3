// Numeric checks for CLI11 options whose refusal reads as a sentence ("--runs: must be at least 1,
// got 0"; "--runs: must be a whole number (at least 1), got '2.5'"). CLI11's own Range and
// PositiveNumber print both bounds with std::to_string: 309 digits for an unbounded side.
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>

namespace sram::app {

namespace detail {

inline std::string plain(double v) {
  std::ostringstream s;
  s.precision(15);  // 1, 0.5, 4294967295, 1e-09
  s << v;
  return s.str();
}

// Parses the whole text as a number; whole = an integer without fraction or exponent.
inline bool parse_number(const std::string& text, bool whole, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  if (whole) {
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (*end != '\0' || errno == ERANGE) return false;
    *out = static_cast<double>(v);
    return true;
  }
  const double v = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// lo/hi: bounds (infinite = none); lo_open: lo itself is refused (> lo rather than >= lo).
inline CLI::Validator bounded(bool whole, double lo, double hi, bool lo_open) {
  const std::string kind = whole ? "a whole number" : "a number";
  std::string rule;
  if (std::isfinite(lo) && std::isfinite(hi))
    rule = (lo_open ? "greater than " + plain(lo) + " and at most " : "between " + plain(lo) + " and ") + plain(hi);
  else if (std::isfinite(lo))
    rule = (lo_open ? "greater than " : "at least ") + plain(lo);
  else if (std::isfinite(hi))
    rule = "at most " + plain(hi);
  const std::string want = kind + (rule.empty() ? "" : " (" + rule + ")");
  std::string desc = whole ? "INT" : "NUMBER";
  if (std::isfinite(lo)) desc += (lo_open ? " > " : " >= ") + plain(lo);
  if (std::isfinite(hi)) desc += " <= " + plain(hi);
  return CLI::Validator(
      [=](std::string& input) -> std::string {
        double v = 0.0;
        if (!parse_number(input, whole, &v)) return "must be " + want + ", got '" + input + "'";
        if (v < lo || v > hi || (lo_open && v == lo)) return "must be " + rule + ", got " + input;
        return std::string{};
      },
      desc);
}

}  // namespace detail

constexpr double kNoBound = std::numeric_limits<double>::infinity();

/// A whole number >= lo (and <= hi): counts, seeds, indices.
inline CLI::Validator whole_at_least(double lo, double hi = kNoBound) { return detail::bounded(true, lo, hi, false); }
/// A number > 0 (and <= hi): lengths, tolerances.
inline CLI::Validator positive(double hi = kNoBound) { return detail::bounded(false, 0.0, hi, true); }
/// A number >= lo (and <= hi).
inline CLI::Validator at_least(double lo, double hi = kNoBound) { return detail::bounded(false, lo, hi, false); }

}  // namespace sram::app
