#pragma once
// Text helpers shared by the app, labtest and coupling: the number formats of messages and
// attributes, join, the FNV-1a hash of provenance and checkpoints, and UTC timestamps. The
// formats differ on purpose (a message quotes 6 digits, a specimen file keeps every bit), so
// each has its own name; none depends on the locale (printf's "C" formatting).
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>
#include <string_view>

namespace drillsim::util {

/// printf "%.{digits}g": `digits` significant digits, trailing zeros dropped.
inline std::string format_g(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

/// Six significant digits ("%.6g"): numbers quoted in messages and descriptions.
inline std::string num(double v) { return format_g(v, 6); }

/// Seventeen significant digits ("%.17g"): reads back as the same double.
inline std::string num_exact(double v) { return format_g(v, 17); }

/// Hexadecimal floating point ("%a"): the exact bits, for hashes of inputs.
inline std::string hex_float(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

/// The items with sep between them ("" for none). Items: any range of strings.
template <class Range>
std::string join(const Range& items, std::string_view sep) {
  std::string out;
  bool first = true;
  for (const auto& x : items) {
    if (!first) out += sep;
    out += x;
    first = false;
  }
  return out;
}

/// 64-bit FNV-1a of s (Fowler–Noll–Vo offset basis and prime), continuing from h.
inline std::uint64_t fnv1a64(std::string_view s, std::uint64_t h = 14695981039346656037ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// h as 16 lower-case hex digits.
inline std::string hex64(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

/// Now as ISO 8601 UTC to the second ("2024-05-01T12:00:00Z").
inline std::string iso8601_utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

}  // namespace drillsim::util
