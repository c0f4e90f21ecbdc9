#pragma once
// Eigen 3.4's SSE product and conjugate of two double quaternions write their result as
// two 16-byte halves. Most results are read back at once as one 32-byte vector (a norm, a
// normalisation, the next product's operand), and a load that needs bytes from two stores
// is not forwarded from them: it waits until both reach the cache (perf: the hottest
// instruction of several solver functions). These full specialisations, chosen over
// Eigen's partial ones for Quaternion<double> operands, compute the same operations in one
// 4-wide register and store it whole. Bit-identical to Eigen's: every lane is the same
// products and sums (a - b as a + (-b), -1 * x exact), which a test checks.
// Included by engine/core/types.h, before any product is instantiated.

#include <Eigen/Core>
#include <Eigen/Geometry>

#if defined(__AVX__) && defined(EIGEN_VECTORIZE_SSE)
#include <immintrin.h>

namespace Eigen::internal {

template <>
struct quat_product<Architecture::Target, Quaternion<double>, Quaternion<double>, double> {
  static inline Quaternion<double> run(const QuaternionBase<Quaternion<double>>& a,
                                       const QuaternionBase<Quaternion<double>>& b) {
    // Eigen's lanes: t1 = (aw bx + ay bz, aw by + ay bw, aw bz - ay bx, aw bw - ay by),
    // t2 = (az bx - ax bz, az by - ax bw, az bz + ax bx, az bw + ax by), then
    // (x, y, z, w) = (t1.0 - t2.1, t1.1 + t2.0, t1.2 + t2.3, t1.3 - t2.2).
    const double* ac = a.coeffs().data();  // x, y, z, w
    const __m256d bv = _mm256_loadu_pd(b.coeffs().data());
    const __m256d b_swapped = _mm256_permute2f128_pd(bv, bv, 0x01);  // bz bw bx by
    const __m256d t1 = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(ac[3]), bv),
                                     _mm256_mul_pd(_mm256_set1_pd(ac[1]),
                                                   _mm256_mul_pd(b_swapped, _mm256_setr_pd(1.0, 1.0, -1.0, -1.0))));
    const __m256d t2 = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(ac[2]), bv),
                                     _mm256_mul_pd(_mm256_set1_pd(ac[0]),
                                                   _mm256_mul_pd(b_swapped, _mm256_setr_pd(-1.0, -1.0, 1.0, 1.0))));
    const __m256d t2_pairs_swapped = _mm256_permute_pd(t2, 0x5);  // t2.1 t2.0 t2.3 t2.2
    Quaternion<double> res;
    _mm256_storeu_pd(res.coeffs().data(),
                     _mm256_add_pd(t1, _mm256_mul_pd(t2_pairs_swapped, _mm256_setr_pd(-1.0, 1.0, 1.0, -1.0))));
    return res;
  }
};

template <>
struct quat_conj<Architecture::Target, Quaternion<double>, double> {
  static inline Quaternion<double> run(const QuaternionBase<Quaternion<double>>& q) {
    Quaternion<double> res;
    const __m256d sign = _mm256_setr_pd(-0.0, -0.0, -0.0, 0.0);  // flips x, y, z as Eigen's mask does
    _mm256_storeu_pd(res.coeffs().data(), _mm256_xor_pd(_mm256_loadu_pd(q.coeffs().data()), sign));
    return res;
  }
};

}  // namespace Eigen::internal

#endif
