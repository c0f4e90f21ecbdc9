#pragma once
// Number scanning shared by the BVH reader and its benchmark: an exact fast path for the short
// decimals of MOTION rows, std::from_chars on the bytes in place for everything else, plus the
// few spellings from_chars does not take ('+1.5', underflow to a subnormal).

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace motionmill::io::detail {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
// Whitespace that does not end a line.
inline bool is_line_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

// Clinger's fast path. When [p, end) starts with  -?D*(.D*)?([eE][+-]?D+)?  (at least one
// digit D in the mantissa) followed by `end` or whitespace, with at most 19 digits in all,
// a mantissa m <= 2^53 and a decimal exponent |e| <= 22, the value is m * 10^e or m / 10^-e:
// both operands are exact doubles, so one IEEE operation gives the correctly rounded result,
// which is the double std::from_chars gives (round to nearest, the default mode). Returns the
// end of the number and sets `out`; returns nullptr (out untouched) for anything else, and
// the caller then takes from_chars. A zero mantissa gives +-0 whatever the exponent.
inline const char* parse_decimal_fast(const char* p, const char* end, double& out) {
  static constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* q = p;
  const bool negative = q != end && *q == '-';
  if (negative) ++q;
  // Digits accumulate without checks; more than 19 of them (where m could wrap) decline.
  std::uint64_t m = 0;
  const char* const int_begin = q;
  for (; q != end; ++q) {
    const auto digit = static_cast<unsigned>(static_cast<unsigned char>(*q) - '0');
    if (digit > 9) break;
    m = m * 10 + digit;
  }
  int num_digits = static_cast<int>(q - int_begin);
  int exp10 = 0;
  if (q != end && *q == '.') {
    const char* const frac_begin = ++q;
    for (; q != end; ++q) {
      const auto digit = static_cast<unsigned>(static_cast<unsigned char>(*q) - '0');
      if (digit > 9) break;
      m = m * 10 + digit;
    }
    exp10 = -static_cast<int>(q - frac_begin);
    num_digits -= exp10;
  }
  if (num_digits > 19) return nullptr;
  if (num_digits == 0) return nullptr;
  if (q != end && (*q == 'e' || *q == 'E')) {
    ++q;
    const bool exp_negative = q != end && *q == '-';
    if (q != end && (*q == '-' || *q == '+')) ++q;
    int e = 0;
    int exp_digits = 0;
    for (; q != end; ++q) {
      const auto digit = static_cast<unsigned>(static_cast<unsigned char>(*q) - '0');
      if (digit > 9) break;
      if (++exp_digits > 4) return nullptr;
      e = e * 10 + static_cast<int>(digit);
    }
    if (exp_digits == 0) return nullptr;
    exp10 += exp_negative ? -e : e;
  }
  if (q != end && !is_space(*q)) return nullptr;
  double v;
  if (m == 0) {
    v = 0.0;
  } else {
    if (m > (std::uint64_t{1} << 53) || exp10 < -22 || exp10 > 22) return nullptr;
    v = exp10 >= 0 ? static_cast<double>(m) * kPow10[exp10] : static_cast<double>(m) / kPow10[-exp10];
  }
  out = negative ? -v : v;
  return q;
}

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
