#pragma once
// Number scanning shared by the BVH reader and its benchmark: std::from_chars on the bytes in
// place, plus the few spellings from_chars does not take ('+1.5', underflow to a subnormal).

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace motionmill::io::detail {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
// Whitespace that does not end a line.
inline bool is_line_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

enum class NumberStatus { kOk, kNotANumber, kNotFinite, kOutOfRange };

// Parses exactly [begin, end) as one number.
inline NumberStatus parse_number(const char* begin, const char* end, double& out) {
  if (begin != end && *begin == '+') {
    ++begin;
    if (begin == end || *begin == '-' || *begin == '+') return NumberStatus::kNotANumber;
  }
  if (begin == end) return NumberStatus::kNotANumber;
  const auto r = std::from_chars(begin, end, out);
  if (r.ec == std::errc::invalid_argument || r.ptr != end) return NumberStatus::kNotANumber;
  if (r.ec == std::errc::result_out_of_range) {
    // from_chars reports underflow as out of range too; a value that tiny is simply ~0.
    char buf[64];
    const size_t n = static_cast<size_t>(end - begin);
    if (n >= sizeof buf) return NumberStatus::kOutOfRange;
    std::memcpy(buf, begin, n);
    buf[n] = '\0';
    const double v = std::strtod(buf, nullptr);
    if (!std::isfinite(v)) return NumberStatus::kOutOfRange;
    out = v;
    return NumberStatus::kOk;
  }
  if (!std::isfinite(out)) return NumberStatus::kNotFinite;
  return NumberStatus::kOk;
}

}  // namespace motionmill::io::detail
