#pragma once
// Degrees -> quaternion for the reader's hot loop. Same result as
// euler_to_quat(order, angles * pi / 180) (engine/math/euler.h; a test holds them within
// 1e-15), but several times cheaper: the half-angle sines and cosines of a whole row come from
// one loop the compiler vectorises (a range reduction in degrees, exact for |angle| < 1e6, then
// Taylor polynomials on [-pi/4, pi/4] with truncation error below 5e-17) instead of a libm
// sincos call per axis. Larger angles take the libm path.

#include <cmath>
#include <cstddef>

#include "engine/core/types.h"
#include "engine/math/euler.h"

namespace motionmill::io::detail {

// out_s[i], out_c[i] = sin, cos of half the angle deg[i] (degrees). Inputs must be finite.
inline void half_angle_sincos_deg(const double* deg, double* out_s, double* out_c, size_t n) {
  constexpr double kHalfDegToRad = 3.14159265358979323846 / 360.0;
  bool any_large = false;
  for (size_t i = 0; i < n; ++i) {
    const double d = deg[i];
    any_large |= !(std::abs(d) < 1e6);
    // half angle = r + quadrant * 90 deg with |r| <= ~45 deg (k need not be exact: r is).
    const double k = std::nearbyint(d * (1.0 / 180.0));
    const double r = (d - 180.0 * k) * kHalfDegToRad;
    const double r2 = r * r;
    // Taylor series: sin to r^15, cos to r^16 (Horner).
    const double s =
        r * (1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 +
            r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0))))))));
    const double c =
        1.0 + r2 * (-1.0 / 2 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 + r2 * (-1.0 / 3628800 +
            r2 * (1.0 / 479001600.0 + r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))))));
    // Quadrant q = k mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    const double q = k - 4.0 * std::floor(k * 0.25);
    const bool odd = q == 1.0 || q == 3.0;
    const double sin_h = odd ? c : s;
    const double cos_h = odd ? s : c;
    out_s[i] = q >= 2.0 ? -sin_h : sin_h;
    out_c[i] = (q == 1.0 || q == 2.0) ? -cos_h : cos_h;
  }
  if (any_large) {
    for (size_t i = 0; i < n; ++i) {
      if (std::abs(deg[i]) < 1e6) continue;
      out_s[i] = std::sin(deg[i] * kHalfDegToRad);
      out_c[i] = std::cos(deg[i] * kHalfDegToRad);
    }
  }
}

// R = R_first * R_second * R_third from the half-angle sines and cosines of the three angles
// (in declared order), axes as euler_axes(order).
inline Quat axis_quats_product(const EulerAxes& axes, const double* s, const double* c) {
  Quat q0(c[0], 0, 0, 0), q1(c[1], 0, 0, 0), q2(c[2], 0, 0, 0);
  q0.coeffs()[axes.first] = s[0];  // coeffs() is x, y, z, w
  q1.coeffs()[axes.second] = s[1];
  q2.coeffs()[axes.third] = s[2];
  return q0 * q1 * q2;
}

// One rotation (tests and cold paths).
inline Quat euler_deg_to_quat(const EulerAxes& axes, double a0, double a1, double a2) {
  const double deg[3] = {a0, a1, a2};
  double s[3], c[3];
  half_angle_sincos_deg(deg, s, c, 3);
  return axis_quats_product(axes, s, c);
}

}  // namespace motionmill::io::detail
