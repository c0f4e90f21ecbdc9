#include "engine/kinematics/fk.h"

#include <gtest/gtest.h>

#include <numbers>

#include "engine/math/so3.h"
#include "tests/common/test_util.h"

namespace motionmill {
namespace {

Skeleton three_joint_arm() {
  SkeletonDesc d;
  d.joints = {{"shoulder", "", Vec3(0, 0, 0), {}},
              {"elbow", "shoulder", Vec3(1, 0, 0), {}},
              {"wrist", "elbow", Vec3(2, 0, 0), {}}};
  return std::move(build_skeleton(d)).value();
}

TEST(ForwardKinematics, KnownAnswerOnThreeJointArm) {
  // Shoulder turns 90 deg about z, elbow another 90: the upper arm points +y, the forearm -x.
  const Skeleton s = three_joint_arm();
  Motion m = make_rest_motion(s, 1, 30);
  m.root_translations[0] = Vec3(10, 0, 0);
  m.rotation(0, 0) = so3_exp(Vec3(0, 0, std::numbers::pi / 2));
  m.rotation(0, 1) = so3_exp(Vec3(0, 0, std::numbers::pi / 2));
  const Poses p = compute_poses(s, m);
  EXPECT_LE((p.position(0, 0) - Vec3(10, 0, 0)).norm(), 1e-14);
  EXPECT_LE((p.position(0, 1) - Vec3(10, 1, 0)).norm(), 1e-14);
  EXPECT_LE((p.position(0, 2) - Vec3(8, 1, 0)).norm(), 1e-14);
  EXPECT_TRUE(test::quat_near(p.global_rotation(0, 2), so3_exp(Vec3(0, 0, std::numbers::pi)), 1e-14));
}

TEST(ForwardKinematics, RestMotionGivesRestPositions) {
  const Skeleton s = test::make_random_skeleton(31, 25);
  const Motion m = make_rest_motion(s, 3, 30);
  const Poses p = compute_poses(s, m);
  const std::vector<Vec3> rest = s.rest_positions();
  for (long long f = 0; f < 3; ++f)
    for (JointIndex j = 0; j < s.num_joints(); ++j)
      EXPECT_LE((p.position(f, j) - rest[static_cast<size_t>(j)]).norm(), 1e-14);
}

// A pose given by global rotations is the motion's FK of the local rotations they make,
// with the root at its offset.
TEST(ForwardKinematics, PositionsOfAGlobalPoseMatchTheMotionsFk) {
  const Skeleton s = test::make_random_skeleton(31, 7);
  Motion m = make_rest_motion(s, 1, 30);
  std::mt19937_64 rng(3);
  for (JointIndex j = 0; j < s.num_joints(); ++j) m.rotation(0, j) = so3_exp(test::random_vec(rng, 1.0));
  m.root_translations[0] = s.offset(0);
  const Poses p = compute_poses(s, m);
  const std::vector<Vec3> x = positions_of_global_pose(s, p.global_rotations);
  for (JointIndex j = 0; j < s.num_joints(); ++j)
    EXPECT_LE((x[static_cast<size_t>(j)] - p.position(0, j)).norm(), 1e-12) << j;
}

TEST(ForwardKinematics, BatchedEqualsScalarOnRandomSkeletons) {
  for (std::uint64_t seed = 100; seed < 110; ++seed) {
    const int joints = 1 + static_cast<int>(seed % 40);
    const Skeleton s = test::make_random_skeleton(seed, joints);
    for (bool translated : {false, true}) {
      const long long frames = 1 + static_cast<long long>(seed % 13);  // partial lane blocks too
      const Motion m = test::make_random_motion(s, seed, frames, translated);
      const size_t n = static_cast<size_t>(frames * joints);
      std::vector<Quat> g1(n), g2(n);
      std::vector<Vec3> p1(n), p2(n);
      ASSERT_TRUE(forward_kinematics(s, m, {0, frames}, g1, p1).ok());
      ASSERT_TRUE(forward_kinematics_batched(s, m, {0, frames}, g2, p2).ok());
      for (size_t i = 0; i < n; ++i) {
        ASSERT_LE((p1[i] - p2[i]).norm(), 1e-12) << "seed " << seed << " i " << i;
        ASSERT_LE((g1[i].coeffs() - g2[i].coeffs()).norm(), 1e-12) << "seed " << seed << " i " << i;
      }
    }
  }
}

TEST(ForwardKinematics, PreservesBoneLengths) {
  const std::uint64_t seed = 41;
  const Skeleton s = test::make_random_skeleton(seed, 31);
  const Motion m = test::make_random_motion(s, seed, 50);
  const Poses p = compute_poses(s, m);
  for (long long f = 0; f < 50; ++f) {
    for (JointIndex j = 1; j < s.num_joints(); ++j) {
      const double len = (p.position(f, j) - p.position(f, s.parent(j))).norm();
      ASSERT_NEAR(len, s.offset(j).norm(), 1e-13) << "seed " << seed << " frame " << f << " joint " << j;
    }
  }
}

TEST(ForwardKinematics, SubRangeMatchesFullRange) {
  const Skeleton s = test::make_random_skeleton(51, 12);
  const Motion m = test::make_random_motion(s, 51, 20);
  const Poses all = compute_poses(s, m);
  std::vector<Quat> g(7 * 12);
  std::vector<Vec3> p(7 * 12);
  ASSERT_TRUE(forward_kinematics_batched(s, m, {5, 7}, g, p).ok());
  for (long long i = 0; i < 7; ++i)
    for (JointIndex j = 0; j < 12; ++j)
      EXPECT_EQ(p[static_cast<size_t>(i * 12 + j)], all.position(5 + i, j));
}

// The pipeline asks the target's FK for positions only: they must be the same bits as
// when the rotations are computed too.
TEST(ForwardKinematics, BatchedPositionsOnlyAreTheSameBits) {
  const Skeleton s = test::make_random_skeleton(71, 31);
  for (const bool translated : {false, true}) {
    const Motion m = test::make_random_motion(s, 71, 13, translated);
    const size_t n = 13 * 31;
    std::vector<Quat> g(n);
    std::vector<Vec3> with(n), without(n, Vec3::Constant(7.0));
    ASSERT_TRUE(forward_kinematics_batched(s, m, {0, 13}, g, with).ok());
    ASSERT_TRUE(forward_kinematics_batched(s, m, {0, 13}, {}, without).ok());
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(with[i], without[i]) << i;
  }
}

// A frame's bits do not depend on its place: in a full block of lanes (the vector
// transposes) or alone (the element-wise tail), so shard boundaries never show.
TEST(ForwardKinematics, AFrameHasTheSameBitsInAFullLaneBlockAndAlone) {
  const Skeleton s = test::make_random_skeleton(83, 31);
  const Motion m = test::make_random_motion(s, 83, 16);
  const size_t n = 16 * 31;
  std::vector<Quat> g(n);
  std::vector<Vec3> p(n);
  ASSERT_TRUE(forward_kinematics_batched(s, m, {0, 16}, g, p).ok());
  for (long long f = 0; f < 16; ++f) {
    std::vector<Quat> g1(31);
    std::vector<Vec3> p1(31);
    ASSERT_TRUE(forward_kinematics_batched(s, m, {f, 1}, g1, p1).ok());
    for (size_t j = 0; j < 31; ++j) {
      ASSERT_EQ(p1[j], p[static_cast<size_t>(f) * 31 + j]) << "frame " << f << " joint " << j;
      ASSERT_EQ(g1[j].coeffs(), g[static_cast<size_t>(f) * 31 + j].coeffs()) << "frame " << f << " joint " << j;
    }
  }
}

TEST(ForwardKinematics, RejectsBadArguments) {
  const Skeleton s = test::make_random_skeleton(61, 5);
  const Motion m = test::make_random_motion(s, 61, 4);
  std::vector<Quat> g(4 * 5);
  std::vector<Vec3> p(3 * 5);
  EXPECT_NE(forward_kinematics(s, m, {0, 4}, g, p).message().find("out_positions: size 15, need 20"),
            std::string::npos);
  EXPECT_FALSE(forward_kinematics_batched(s, m, {2, 4}, g, {}).ok());
  EXPECT_TRUE(forward_kinematics_batched(s, m, {0, 4}, g, {}).ok());  // positions not wanted
}

}  // namespace
}  // namespace motionmill
