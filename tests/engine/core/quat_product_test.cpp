// engine/core/detail/quat_product_avx.h: the product and conjugate of two Quat give
// exactly the bits of Eigen 3.4's SSE code (each lane's products and sums in its order).

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "engine/core/types.h"

namespace motionmill {
namespace {

// Eigen's SSE quat_product, lane by lane: t1 = ww*xy + yy*zw and t2 = zz*xy - xx*zw, then
// xy = t1 -/+ swap(t2); t1 = ww*zw - yy*xy and t2 = zz*zw + xx*xy, then zw = t1 +/- swap(t2).
Quat eigen_sse_product(const Quat& a, const Quat& b) {
  const double ax = a.x(), ay = a.y(), az = a.z(), aw = a.w();
  const double bx = b.x(), by = b.y(), bz = b.z(), bw = b.w();
  const double x = (aw * bx + ay * bz) - (az * by - ax * bw);
  const double y = (aw * by + ay * bw) + (az * bx - ax * bz);
  const double z = (aw * bz - ay * bx) + (az * bw + ax * by);
  const double w = (aw * bw - ay * by) - (az * bz + ax * bx);
  return Quat(w, x, y, z);
}

bool same_bits(const Quat& p, const Quat& q) { return std::memcmp(p.coeffs().data(), q.coeffs().data(), 32) == 0; }

std::vector<Quat> samples() {
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Quat> qs;
  for (int i = 0; i < 2000; ++i) {
    Quat q(n(rng), n(rng), n(rng), n(rng));
    if (i % 2 == 0) q.normalize();
    if (i % 7 == 0) q.coeffs() *= 1e-200;  // products that underflow to subnormals and zero
    qs.push_back(q);
  }
  // Signed zeros, ones and a NaN: where a - b and a + (-b) could differ, they must not.
  qs.push_back(Quat(1, 0, 0, 0));
  qs.push_back(Quat(-0.0, -0.0, 0.0, -0.0));
  qs.push_back(Quat(0.0, -1.0, -0.0, 1.0));
  qs.push_back(Quat(std::numeric_limits<double>::quiet_NaN(), 1, 2, 3));
  qs.push_back(Quat(std::numeric_limits<double>::infinity(), 1, -1, 0));
  return qs;
}

TEST(QuatProduct, IsEigensSseArithmeticBitForBit) {
  const std::vector<Quat> qs = samples();
  int checked = 0;
  for (size_t i = 0; i + 1 < qs.size(); ++i) {
    for (const size_t j : {i + 1, qs.size() - 1 - i % 5, i}) {
      const Quat got = qs[i] * qs[j];
      const Quat want = eigen_sse_product(qs[i], qs[j]);
      const bool nan = std::isnan(want.coeffs().sum());
      if (nan) {
        // NaN payloads aside, the NaN lanes must match.
        for (int c = 0; c < 4; ++c) EXPECT_EQ(std::isnan(got.coeffs()[c]), std::isnan(want.coeffs()[c])) << i;
      } else {
        ASSERT_TRUE(same_bits(got, want)) << "pair " << i << ", " << j << ": " << got.coeffs().transpose()
                                          << " against " << want.coeffs().transpose();
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 6000);
}

TEST(QuatProduct, ConjugateFlipsTheVectorPartsSignBitsOnly) {
  for (const Quat& q : samples()) {
    const Quat c = q.conjugate();
    const Quat want(q.w(), -q.x(), -q.y(), -q.z());  // negation: the sign bit alone, NaN included
    EXPECT_EQ(std::memcmp(c.coeffs().data(), want.coeffs().data(), 32), 0) << q.coeffs().transpose();
  }
}

TEST(QuatProduct, ChainsAndInversesStayRotations) {
  // The operator is used through products of products and inverse(): a unit result.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  Quat acc = Quat::Identity();
  for (int i = 0; i < 1000; ++i) {
    const Quat q = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    acc = (acc * q).normalized();
    const Quat back = acc * acc.inverse();
    EXPECT_NEAR(back.w(), 1.0, 1e-14);
    EXPECT_NEAR(back.vec().norm(), 0.0, 1e-14);
  }
}

}  // namespace
}  // namespace motionmill
