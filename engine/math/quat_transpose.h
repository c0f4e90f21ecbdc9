#pragma once
// Four quaternions into SIMD lanes: x[l], y[l], z[l], w[l] of quaternion l. A 4x4
// transpose in eight AVX2 shuffles where the compiler made sixteen element copies (most
// of the batched FK's time); element-wise without AVX2. Pure data movement: the same bits.

#if defined(__AVX2__)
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

}  // namespace motionmill
