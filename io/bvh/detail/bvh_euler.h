#pragma once
// Degrees -> quaternion for the reader's hot loop, in lanes. Same rotation as
// euler_to_quat(order, angles * pi / 180) (engine/math/euler.h; tests hold them within a few
// ulps), several times cheaper, in two branch-free loops the compiler vectorises:
//   1. half_angle_sincos_deg: sine and cosine of half of every angle of a row. Range reduction
//      in degrees by the nearest multiple of 180 (exact: d - 180 k needs no rounding), Taylor
//      polynomials on [-pi/4, pi/4] (truncation below 5e-17), quadrant fix-up by selects on
//      k mod 4. Exact multiples of 180 degrees give exact 0 and +-1. Angles of 1e6 degrees and
//      more take libm (the reduction is clamped for them so the loop stays branch-free).
//   2. axis_products: R_first * R_second * R_third expanded once for any three distinct axes
//      (16 products, no full quaternion multiplications), over all the joints of a row, in
//      planes padded to plane_stride.
// Both are pure functions of their inputs: the serial and the parallel reader get the same bits.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "engine/core/types.h"
#include "engine/math/euler.h"

namespace motionmill::io::detail {

// out_s[i], out_c[i] = sin, cos of half the angle deg[i] (degrees). Inputs must be finite.
inline void half_angle_sincos_deg(const double* __restrict deg, double* __restrict out_s, double* __restrict out_c,
                                  size_t n) {
  constexpr double kHalfDegToRad = 3.14159265358979323846 / 360.0;
  constexpr double kLimit = 1e6;  // |k| < 5556 fits an int; beyond, libm below
  std::int64_t num_large = 0;  // 64-bit: the same lane width as the doubles (AVX2 vectorises it)
  for (size_t i = 0; i < n; ++i) {
    num_large += std::abs(deg[i]) < kLimit ? 0 : 1;
    const double d = std::min(std::max(deg[i], -kLimit), kLimit);
    // half angle = r + 90 k degrees with |r| <= 45 degrees.
    const double k = std::nearbyint(d * (1.0 / 180.0));
    // k mod 4 as -2..2 (exact), compared as doubles so the selects stay one lane width.
    const double quadrant = k - 4.0 * std::nearbyint(k * 0.25);
    const double r = (d - 180.0 * k) * kHalfDegToRad;
    const double r2 = r * r;
    // Taylor series: sin to r^15, cos to r^16 (Horner).
    const double s =
        r * (1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 +
            r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0))))))));
    const double c =
        1.0 + r2 * (-1.0 / 2 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 + r2 * (-1.0 / 3628800 +
            r2 * (1.0 / 479001600.0 + r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))))));
    // Quadrant: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    const bool odd = std::abs(quadrant) == 1.0;                      // 1, 3
    const bool negate_sin = (quadrant > 1.5) | (quadrant < -0.5);     // 2, 3
    const bool negate_cos = (quadrant > 0.5) | (quadrant < -1.5);     // 1, 2
    const double sin_h = odd ? c : s;
    const double cos_h = odd ? s : c;
    out_s[i] = negate_sin ? -sin_h : sin_h;
    out_c[i] = negate_cos ? -cos_h : cos_h;
  }
  if (num_large != 0) {
    for (size_t i = 0; i < n; ++i) {
      if (std::abs(deg[i]) < kLimit) continue;
      out_s[i] = std::sin(deg[i] * kHalfDegToRad);
      out_c[i] = std::cos(deg[i] * kHalfDegToRad);
    }
  }
}

// +1 when (first, second, third) is a cyclic order of (x, y, z) (e_first * e_second = +e_third),
// -1 otherwise.
inline double axes_parity(const EulerAxes& axes) { return (axes.second - axes.first + 3) % 3 == 1 ? 1.0 : -1.0; }

// Planes of n values padded to this stride: each plane then starts where a vector store of
// the loop before it started, so that the next loop's vector loads of a plane are each
// served by one store (a load spanning two stores is not forwarded: it waits for both to
// reach the cache).
inline size_t plane_stride(size_t n) { return (n + 7) / 8 * 8; }

// For n joints, with s, c = [3][stride] half-angle sines and cosines (plane p = the p-th
// declared angle of every joint, in its first n values) and parity[n] = axes_parity of each
// joint's axes: the quaternion R_first * R_second * R_third as out = [4][stride] planes (w,
// then the first, second and third axis' components). With e_a e_b = p e_c, e_b e_c = p e_a, e_a e_c = -p e_b:
//   w = c0 c1 c2 - p s0 s1 s2,   first  = s0 c1 c2 + p c0 s1 s2,
//   second = c0 s1 c2 - p s0 c1 s2,   third = c0 c1 s2 + p s0 s1 c2.
inline void axis_products(const double* __restrict s, const double* __restrict c, const double* __restrict parity,
                          size_t n, size_t stride, double* __restrict out) {
  for (size_t j = 0; j < n; ++j) {
    const double s0 = s[j], s1 = s[stride + j], s2 = s[2 * stride + j];
    const double c0 = c[j], c1 = c[stride + j], c2 = c[2 * stride + j];
    const double p = parity[j];
    const double c0c1 = c0 * c1, s0s1 = s0 * s1, c0s1 = c0 * s1, s0c1 = s0 * c1;
    out[j] = c0c1 * c2 - p * (s0s1 * s2);
    out[stride + j] = s0c1 * c2 + p * (c0s1 * s2);
    out[2 * stride + j] = c0s1 * c2 - p * (s0c1 * s2);
    out[3 * stride + j] = c0c1 * s2 + p * (s0s1 * c2);
  }
}
// The same with unpadded planes (stride n).
inline void axis_products(const double* __restrict s, const double* __restrict c, const double* __restrict parity,
                          size_t n, double* __restrict out) {
  axis_products(s, c, parity, n, n, out);
}

// Joint j from the planes of axis_products (plane stride `stride`), stored straight into
// `out`. (Built in a local Quat and copied, its four 8-byte stores at per-joint offsets were
// read back by one 32-byte load that store forwarding cannot serve: a stall per joint, a
// third of the reader's Euler conversion.)
inline void store_quat_from_products(const EulerAxes& axes, const double* products, size_t stride, size_t j, Quat& out) {
  double* xyzw = out.coeffs().data();  // coeffs() is x, y, z, w
  xyzw[3] = products[j];
  xyzw[axes.first] = products[stride + j];
  xyzw[axes.second] = products[2 * stride + j];
  xyzw[axes.third] = products[3 * stride + j];
}

inline Quat quat_from_products(const EulerAxes& axes, const double* products, size_t n, size_t j) {
  Quat q;
  store_quat_from_products(axes, products, n, j, q);
  return q;
}

// One rotation (tests and cold paths): the same two loops with n = 1.
inline Quat euler_deg_to_quat(const EulerAxes& axes, double a0, double a1, double a2) {
  const double deg[3] = {a0, a1, a2};
  double s[3], c[3], products[4];
  half_angle_sincos_deg(deg, s, c, 3);
  const double parity = axes_parity(axes);
  axis_products(s, c, &parity, 1, products);
  return quat_from_products(axes, products, 1, 0);
}

}  // namespace motionmill::io::detail
