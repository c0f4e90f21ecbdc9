#pragma once
// Quaternions into SIMD lanes and back: x[l], y[l], z[l], w[l] of quaternion l. A 4x4
// transpose in eight AVX2 shuffles where the compiler made sixteen element copies (most
// of the batched FK's time); element-wise without AVX2. Pure data movement: the same bits.

#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/core/types.h"

namespace motionmill {

inline void quats_to_lanes(const Quat& a, const Quat& b, const Quat& c, const Quat& d, double* x, double* y,
                           double* z, double* w) {
#if defined(__AVX2__)
  // Eigen stores a quaternion as x, y, z, w.
  const __m256d qa = _mm256_loadu_pd(a.coeffs().data()), qb = _mm256_loadu_pd(b.coeffs().data());
  const __m256d qc = _mm256_loadu_pd(c.coeffs().data()), qd = _mm256_loadu_pd(d.coeffs().data());
  const __m256d xz_ab = _mm256_unpacklo_pd(qa, qb), yw_ab = _mm256_unpackhi_pd(qa, qb);  // xa xb za zb / ya yb wa wb
  const __m256d xz_cd = _mm256_unpacklo_pd(qc, qd), yw_cd = _mm256_unpackhi_pd(qc, qd);
  _mm256_storeu_pd(x, _mm256_permute2f128_pd(xz_ab, xz_cd, 0x20));
  _mm256_storeu_pd(z, _mm256_permute2f128_pd(xz_ab, xz_cd, 0x31));
  _mm256_storeu_pd(y, _mm256_permute2f128_pd(yw_ab, yw_cd, 0x20));
  _mm256_storeu_pd(w, _mm256_permute2f128_pd(yw_ab, yw_cd, 0x31));
#else
  const Quat* q[4] = {&a, &b, &c, &d};
  for (int l = 0; l < 4; ++l) {
    x[l] = q[l]->x();
    y[l] = q[l]->y();
    z[l] = q[l]->z();
    w[l] = q[l]->w();
  }
#endif
}

// The way back: lanes l = 0..3 of x, y, z, w into quaternions a, b, c, d.
inline void lanes_to_quats(const double* x, const double* y, const double* z, const double* w, Quat& a, Quat& b,
                           Quat& c, Quat& d) {
#if defined(__AVX2__)
  const __m256d lx = _mm256_loadu_pd(x), ly = _mm256_loadu_pd(y), lz = _mm256_loadu_pd(z), lw = _mm256_loadu_pd(w);
  const __m256d xy_02 = _mm256_unpacklo_pd(lx, ly), xy_13 = _mm256_unpackhi_pd(lx, ly);  // x0 y0 x2 y2 / x1 y1 x3 y3
  const __m256d zw_02 = _mm256_unpacklo_pd(lz, lw), zw_13 = _mm256_unpackhi_pd(lz, lw);
  _mm256_storeu_pd(a.coeffs().data(), _mm256_permute2f128_pd(xy_02, zw_02, 0x20));
  _mm256_storeu_pd(b.coeffs().data(), _mm256_permute2f128_pd(xy_13, zw_13, 0x20));
  _mm256_storeu_pd(c.coeffs().data(), _mm256_permute2f128_pd(xy_02, zw_02, 0x31));
  _mm256_storeu_pd(d.coeffs().data(), _mm256_permute2f128_pd(xy_13, zw_13, 0x31));
#else
  Quat* q[4] = {&a, &b, &c, &d};
  for (int l = 0; l < 4; ++l) *q[l] = Quat(w[l], x[l], y[l], z[l]);
#endif
}

// Eight quaternions q[0..7] into 8-wide lanes x, y, z, w (whole 64-byte stores, so that
// 8-wide loads of the lanes are forwarded from them; element stores are not). Returns
// false, doing nothing, without AVX-512.
inline bool quats_to_lanes8(const Quat* const q[8], double* x, double* y, double* z, double* w) {
#if defined(__AVX512F__)
  const auto pair = [](const Quat& a, const Quat& b) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(a.coeffs().data())),
                              _mm256_loadu_pd(b.coeffs().data()), 1);
  };
  const __m512d q01 = pair(*q[0], *q[1]), q23 = pair(*q[2], *q[3]);
  const __m512d q45 = pair(*q[4], *q[5]), q67 = pair(*q[6], *q[7]);
  // Per 128-bit lane: x0 x2 | z0 z2 | x1 x3 | z1 z3 and y0 y2 | w0 w2 | y1 y3 | w1 w3.
  const __m512d xz_a = _mm512_unpacklo_pd(q01, q23), yw_a = _mm512_unpackhi_pd(q01, q23);
  const __m512d xz_b = _mm512_unpacklo_pd(q45, q67), yw_b = _mm512_unpackhi_pd(q45, q67);
  const __m512i first = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), second = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
  _mm512_storeu_pd(x, _mm512_permutex2var_pd(xz_a, first, xz_b));
  _mm512_storeu_pd(z, _mm512_permutex2var_pd(xz_a, second, xz_b));
  _mm512_storeu_pd(y, _mm512_permutex2var_pd(yw_a, first, yw_b));
  _mm512_storeu_pd(w, _mm512_permutex2var_pd(yw_a, second, yw_b));
  return true;
#else
  (void)q;
  (void)x;
  (void)y;
  (void)z;
  (void)w;
  return false;
#endif
}

}  // namespace motionmill
