// turn_skeleton + turn_motion: every rest and posed position (joint translations
// included) becomes the turn times the original; the half turn negates up.

#include "engine/motion/world_turn.h"

#include <gtest/gtest.h>

#include "engine/kinematics/fk.h"
#include "tests/common/test_util.h"

namespace motionmill {
namespace {

TEST(WorldTurn, EveryRestAndPosedPositionIsTurned) {
  const Skeleton skeleton = test::make_random_skeleton(3, 9);
  const Motion motion = test::make_random_motion(skeleton, 4, 12, /*translated=*/true);
  ASSERT_TRUE(motion.has_joint_translations());
  const Quat turn(Eigen::AngleAxisd(2.2, Vec3(0.3, -1.0, 0.4).normalized()));
  Result<Skeleton> turned = turn_skeleton(skeleton, turn);
  ASSERT_TRUE(turned.ok()) << turned.status().to_string();
  Motion turned_motion = motion;
  turn_motion(turned_motion, turn);
  ASSERT_TRUE(validate_motion(*turned, turned_motion).ok());

  const std::vector<Vec3> rest = skeleton.rest_positions(), turned_rest = turned->rest_positions();
  for (size_t j = 0; j < rest.size(); ++j) EXPECT_LE((turned_rest[j] - turn * rest[j]).norm(), 1e-12);
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j) {
    ASSERT_EQ(turned->end_site(j).has_value(), skeleton.end_site(j).has_value());
    if (skeleton.end_site(j)) {
      EXPECT_LE((*turned->end_site(j) - turn * *skeleton.end_site(j)).norm(), 1e-12);
    }
  }
  const Poses before = compute_poses(skeleton, motion), after = compute_poses(*turned, turned_motion);
  for (long long f = 0; f < motion.num_frames(); ++f) {
    for (JointIndex j = 0; j < skeleton.num_joints(); ++j)
      EXPECT_LE((after.position(f, j) - turn * before.position(f, j)).norm(), 1e-9) << "frame " << f << " joint " << j;
  }
}

TEST(WorldTurn, TheHalfTurnAfterAnAxisNegatesItAndTheAxisBefore) {
  const Vec3 p(1, 2, 3);
  EXPECT_LE((half_turn_after(Axis::kY) * p - Vec3(-1, -2, 3)).norm(), 1e-12);
  EXPECT_LE((half_turn_after(Axis::kZ) * p - Vec3(1, -2, -3)).norm(), 1e-12);
  EXPECT_LE((half_turn_after(Axis::kX) * p - Vec3(-1, 2, -3)).norm(), 1e-12);
}

}  // namespace
}  // namespace motionmill
