#pragma once
// fast_atan2(y, x): std::atan2 without branches, so a loop over arrays of (y, x) is
// vectorised by the compiler (the metrics take one angle per bone per frame; libm's
// atan2 is a scalar call with data-dependent branches).
//
// Contract: same result as std::atan2 within 2 ulp for every finite or infinite input
// (radians in [-pi, pi]), including the signed zeros (atan2(+-0, -0) = +-pi,
// atan2(+-0, +0) = +-0), both-infinite inputs (+-pi/4, +-3pi/4) and tiny ratios
// (|y/x| down to the subnormals: the result is y/x, rounded once). NaN in -> NaN out.
// It does not set errno and raises no exception beyond the IEEE flags of its arithmetic.
// Deterministic: a pure function of its inputs (no FMA contraction in this project), so
// a SIMD lane and a scalar tail give the same bits.
//
// Method: q = min(|y|,|x|) / max(|y|,|x|) in [0, 1]; atan(q) by a three-way reduction
//   q <= tan(pi/16):                 atan(q)
//   tan(pi/16) < q <= tan(3pi/16):   pi/8 + atan((q - tan(pi/8)) / (1 + q tan(pi/8)))
//   q > tan(3pi/16):                 pi/4 + atan((q - 1) / (q + 1))
// so the reduced argument r has |r| <= tan(pi/16) ~ 0.199, where the Taylor series
// r - r^3/3 + r^5/5 - ... truncated after r^23 has a relative error < 1e-18 (the first
// omitted term, r^25/25, bounds it: the series alternates). The octant is then restored
// with constants split in a high and a low double so the additions lose no bits.

#include <cmath>

namespace motionmill {

namespace fast_atan2_detail {
// pi/8 as hi + lo with hi rounded to 49 significant bits, so k * hi is exact for the
// integers k = 0..8 (k hi fits 53 bits) and k pi/8 = k hi + k lo to ~2^-100 relative.
inline constexpr double kPi8Hi = 0x1.921fb54442d20p-2, kPi8Lo = -0x1.ee59d9cceba40p-52;
// tan(pi/8) = sqrt(2) - 1 as hi + lo; the reduction thresholds tan(pi/16), tan(3pi/16).
inline constexpr double kTanPi8Hi = 0x1.a827999fcef32p-2, kTanPi8Lo = 0x1.08b2fb1366ea9p-56;
inline constexpr double kTanPi16 = 0.19891236737965800691;
inline constexpr double kTan3Pi16 = 0.66817863791929891999;
}  // namespace fast_atan2_detail

// atan(r) for |r| <= tan(pi/16) (Taylor series through r^23; Horner in r^2).
inline double fast_atan_reduced(double r) {
  const double z = r * r;
  double p = -1.0 / 23.0;
  p = 1.0 / 21.0 + z * p;
  p = -1.0 / 19.0 + z * p;
  p = 1.0 / 17.0 + z * p;
  p = -1.0 / 15.0 + z * p;
  p = 1.0 / 13.0 + z * p;
  p = -1.0 / 11.0 + z * p;
  p = 1.0 / 9.0 + z * p;
  p = -1.0 / 7.0 + z * p;
  p = 1.0 / 5.0 + z * p;
  p = -1.0 / 3.0 + z * p;
  return r + r * (z * p);
}

inline double fast_atan2(double y, double x) {
  using namespace fast_atan2_detail;
  // Written for GCC 12's vectoriser (the point of this function): every operation runs
  // for every input and only finished values are selected, all tests are quiet
  // comparisons (an ordinary `>` could trap on NaN, so GCC will not if-convert it), and
  // the signs are factors +-1 (exact). Integer lanes, logic on several masks, precomputed
  // select operands or std::signbit each stopped the loop of a caller from vectorising.
  const double ay = std::fabs(y), ax = std::fabs(x);
  const bool swap = std::isgreater(ay, ax);
  const double num = swap ? ax : ay, den = swap ? ay : ax;
  // 0/0 -> 0/1 = 0 (num <= den, so den == 0 means both are zero: atan2 of two zeros is a
  // multiple of pi, chosen by the signs below); inf/inf -> 1 (the diagonal). NaN inputs
  // are returned as NaN at the end.
  // Bitwise on ints, not && (a branch GCC would not if-convert; clang warns on & of bools).
  const bool both_inf = (static_cast<int>(std::isinf(num)) & static_cast<int>(std::isinf(den))) != 0;
  const double q_ratio = num / (den == 0.0 ? 1.0 : den);
  const double q = both_inf ? 1.0 : q_ratio;

  // Reduce q in [0, 1] to |r| <= tan(pi/16), one division for the three cases;
  // atan(q) = base pi/8 + atan(r), base in {0, 1, 2}.
  const bool mid = std::isgreater(q, kTanPi16), high = std::isgreater(q, kTan3Pi16);
  const double r_num = high ? q - 1.0 : (mid ? (q - kTanPi8Hi) - kTanPi8Lo : q);
  const double r_den = high ? q + 1.0 : (mid ? 1.0 + q * kTanPi8Hi : 1.0);
  const double base = high ? 2.0 : (mid ? 1.0 : 0.0);
  const double t = fast_atan_reduced(r_num / r_den);

  // Octant: x >= 0 (sign bit clear): swap ? pi/2 - atan(q) : atan(q);
  //         x < 0:                   swap ? pi/2 + atan(q) : pi - atan(q).
  // So the angle is k pi/8 + sign t with k = offset + sign base in 0..8, and
  // k hi + (k lo + sign t) rounds once (k hi is exact, see kPi8Hi).
  const double sign_x = std::copysign(1.0, x);           // -1 for x < 0 and x = -0
  const double sign = swap ? -sign_x : sign_x;           // of atan(q) in the angle
  const double offset = swap ? 4.0 : 4.0 - 4.0 * sign_x;  // 4, or 0 (x >= 0) / 8 (x < 0)
  const double k = offset + sign * base;
  const double a = k * kPi8Hi + (k * kPi8Lo + sign * t);
  return std::isunordered(x, y) ? x + y : std::copysign(a, y);
}

}  // namespace motionmill
