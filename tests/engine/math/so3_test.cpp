#include "engine/math/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/common/test_util.h"

namespace motionmill {
namespace {

using test::quat_near;
using test::random_quat;
using test::random_vec;

TEST(So3, ExpOfKnownRotationVector) {
  const Quat q = so3_exp(Vec3(0, 0, std::numbers::pi / 2));
  const Vec3 r = q * Vec3::UnitX();
  EXPECT_NEAR(r.x(), 0.0, 1e-15);
  EXPECT_NEAR(r.y(), 1.0, 1e-15);
  EXPECT_NEAR(r.z(), 0.0, 1e-15);
}

TEST(So3, ExpLogRoundTripOnRandomRotationVectors) {
  const std::uint64_t seed = 11;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < 2000; ++i) {
    // Angles from tiny (Taylor branch) to just below pi.
    Vec3 w = random_vec(rng, 1.0).normalized() * std::pow(10.0, -8.0 + 8.5 * (i % 100) / 100.0);
    if (w.norm() >= std::numbers::pi) w *= 3.1 / w.norm();
    const Vec3 back = so3_log(so3_exp(w));
    ASSERT_LE((back - w).norm(), 1e-12 * std::max(1.0, w.norm())) << "seed " << seed << " i " << i;
    ASSERT_NEAR(so3_exp(w).norm(), 1.0, 1e-15);
  }
}

TEST(So3, LogExpRoundTripOnRandomQuaternions) {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 1000; ++i) {
    const Quat q = random_quat(rng);
    EXPECT_TRUE(quat_near(so3_exp(so3_log(q)), q, 1e-12)) << "seed 12 i " << i;
    EXPECT_LE(so3_log(q).norm(), std::numbers::pi + 1e-12);
  }
}

TEST(So3, SwingTwistRecomposesAndTwistIsAboutAxis) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 500; ++i) {
    const Quat q = random_quat(rng);
    const Vec3 axis = random_vec(rng).normalized();
    const SwingTwist st = swing_twist(q, axis);
    EXPECT_TRUE(quat_near(st.swing * st.twist, q, 1e-12));
    // The twist leaves the axis fixed; the swing's axis is orthogonal to it.
    EXPECT_LE((st.twist * axis - axis).norm(), 1e-12);
    EXPECT_LE(std::abs(st.swing.vec().dot(axis)), 1e-12);
  }
}

TEST(So3, RotationBetweenIsMinimalAndHandlesOppositeVectors) {
  std::mt19937_64 rng(14);
  for (int i = 0; i < 500; ++i) {
    const Vec3 a = random_vec(rng), b = random_vec(rng);
    const Quat q = rotation_between(a, b);
    EXPECT_LE((q * a.normalized() - b.normalized()).norm(), 1e-12);
    // Minimal: the rotation axis is orthogonal to both vectors.
    EXPECT_LE(std::abs(q.vec().dot(a)), 1e-12 * a.norm());
  }
  for (const Vec3& a : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, -1), Vec3(0.3, -2, 0.1)}) {
    const Quat q = rotation_between(a, -a);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LE((q * a + a).norm(), 1e-12 * a.norm());
  }
  EXPECT_TRUE(quat_near(rotation_between(Vec3::Zero(), Vec3::UnitX()), Quat::Identity(), 0));
}

TEST(So3, WeightedKabschRecoversAKnownRotation) {
  std::mt19937_64 rng(15);
  for (int i = 0; i < 200; ++i) {
    const Quat truth = random_quat(rng);
    std::vector<Vec3> from, to;
    std::vector<double> w;
    for (int k = 0; k < 2 + i % 4; ++k) {
      from.push_back(random_vec(rng));
      to.push_back(truth * from.back());
      w.push_back(0.1 + (k % 3));
    }
    EXPECT_TRUE(quat_near(kabsch(from, to, w), truth, 1e-10)) << "seed 15 i " << i;
  }
}

TEST(So3, KabschHasDeterminantPlusOneForReflectedInput) {
  // A mirror image cannot be matched by a rotation; the result must still be a rotation.
  std::vector<Vec3> from = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  std::vector<Vec3> to = {Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  const Quat q = kabsch(from, to);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_NEAR(q.toRotationMatrix().determinant(), 1.0, 1e-12);
}

TEST(So3, KabschOnCollinearVectorsFallsBackToMinimalRotation) {
  std::vector<Vec3> from = {Vec3(1, 0, 0), Vec3(2, 0, 0)};
  std::vector<Vec3> to = {Vec3(0, 1, 0), Vec3(0, 2, 0)};
  EXPECT_TRUE(quat_near(kabsch(from, to), rotation_between(Vec3::UnitX(), Vec3::UnitY()), 1e-12));
}

// A pelvis whose two hip bones go to opposite sides (±x) of a reference: only that one
// direction is determined. The fit keeps the prior (the parent's rotation) about it and
// swings the determined direction into place; the old fallback took the weighted mean of
// the bones (down-forward here) onto the mean of the targets (a sliver of +x, left and
// right not quite cancelling) and turned the pelvis by ~90 degrees.
TEST(So3, KabschWithOneDeterminedDirectionKeepsThePriorAboutIt) {
  const std::vector<Vec3> from = {Vec3(2.1066, -1.5928, 1.1171), Vec3(-1.8646, -1.5928, 1.1171)};
  const std::vector<Vec3> to = {Vec3(8.2817, 0, 0), Vec3(-8.2817, 0, 0)};
  const std::vector<double> w = {from[0].norm(), from[1].norm()};
  for (const Quat& prior : {Quat::Identity(), so3_exp(Vec3(0.5, 0, 0)), so3_exp(Vec3(0.2, 0.3, -0.1))}) {
    const Quat r = kabsch(from, to, w, prior);
    // The determined direction: h = sum w from to^T has one column, along the weighted
    // difference of the two bones; it must land on +x.
    const Vec3 u = (w[0] * from[0] - w[1] * from[1]).normalized();
    EXPECT_NEAR((r * u - Vec3::UnitX()).norm(), 0.0, 1e-12);
    // And the rest of the rotation is the prior's: the minimal swing from it.
    EXPECT_TRUE(quat_near(r, rotation_between(prior * u, Vec3::UnitX()) * prior, 1e-12));
  }
  // Nothing determined (all zero): the prior itself.
  const Quat p = so3_exp(Vec3(0.1, 0.2, 0.3));
  const std::vector<Vec3> zero = {Vec3::Zero(), Vec3::Zero()};
  EXPECT_TRUE(quat_near(kabsch(zero, zero, {}, p), p, 1e-15));
  // Exactly opposite pairs map to their own line: x -> y for (x, -x) -> (y, -y).
  EXPECT_NEAR((kabsch(std::vector<Vec3>{Vec3::UnitX(), -Vec3::UnitX()},
                      std::vector<Vec3>{Vec3::UnitY(), -Vec3::UnitY()}) *
                   Vec3::UnitX() -
               Vec3::UnitY())
                  .norm(),
              0.0, 1e-12);
}

TEST(So3, AngleBetweenIsSignAware) {
  const Quat q = so3_exp(Vec3(0.3, 0.1, -0.2));
  const Quat neg(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR(angle_between(q, neg), 0.0, 1e-15);
  EXPECT_NEAR(angle_between(Quat::Identity(), so3_exp(Vec3(0, 0.5, 0))), 0.5, 1e-14);
}

}  // namespace
}  // namespace motionmill
