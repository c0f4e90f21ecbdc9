// validate_motion: the fast all-clean pass must let through exactly what the exact checks
// accept, and every rejection keeps its message, frame and joint.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "engine/motion/motion.h"
#include "tests/common/test_util.h"

namespace motionmill {
namespace {

class ValidateMotion : public ::testing::Test {
 protected:
  void SetUp() override {
    skeleton_ = test::make_random_skeleton(4, 7);
    motion_ = test::make_random_motion(skeleton_, 9, 50, /*translated=*/true);
    ASSERT_TRUE(motion_.has_joint_translations());
    ASSERT_TRUE(validate_motion(skeleton_, motion_).ok()) << validate_motion(skeleton_, motion_).to_string();
  }
  Skeleton skeleton_;
  Motion motion_;
};

TEST_F(ValidateMotion, NonFiniteRootTranslationNamesFrameAndRoot) {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    Motion m = motion_;
    m.root_translations[17].y() = bad;
    const Status s = validate_motion(skeleton_, m);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), ErrorCode::kNumeric);
    EXPECT_NE(s.to_string().find("root translation is not finite"), std::string::npos) << s.to_string();
    EXPECT_EQ(s.context().frame, 17);
    EXPECT_EQ(s.context().joint, skeleton_.joint_name(0));
  }
}

TEST_F(ValidateMotion, NonFiniteJointTranslationNamesFrameAndJoint) {
  Motion m = motion_;
  m.joint_translations[static_cast<size_t>(33 * m.num_joints + 5)].z() = std::numeric_limits<double>::infinity();
  const Status s = validate_motion(skeleton_, m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.to_string().find("joint translation is not finite"), std::string::npos) << s.to_string();
  EXPECT_EQ(s.context().frame, 33);
  EXPECT_EQ(s.context().joint, skeleton_.joint_name(5));
}

TEST_F(ValidateMotion, WorstNonUnitQuaternionIsNamed) {
  Motion m = motion_;
  m.rotation(3, 2).coeffs() *= 1.0 + 5e-6;
  m.rotation(40, 4).coeffs() *= 1.0 - 3e-5;  // the worst
  m.rotation(41, 4).coeffs() *= 1.0 + 2e-6;
  const Status s = validate_motion(skeleton_, m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.to_string().find("rotation not unit length"), std::string::npos) << s.to_string();
  EXPECT_EQ(s.context().frame, 40);
  EXPECT_EQ(s.context().joint, skeleton_.joint_name(4));
}

TEST_F(ValidateMotion, NaNQuaternionIsTheWorst) {
  Motion m = motion_;
  m.rotation(10, 1).coeffs() *= 1.0 + 1e-3;
  m.rotation(20, 3).w() = std::numeric_limits<double>::quiet_NaN();
  const Status s = validate_motion(skeleton_, m);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.context().frame, 20);
  EXPECT_EQ(s.context().joint, skeleton_.joint_name(3));
}

TEST_F(ValidateMotion, ToleranceBoundaryIsDecidedOnTheNorm) {
  // |q| - 1 just inside and just outside 1e-6 (the fast pass defers both to the exact test).
  for (double dev : {0.9999e-6, 0.99999999e-6, 1.00001e-6, 1.01e-6}) {
    Motion m = motion_;
    Quat& q = m.rotation(25, 6);
    q.normalize();
    q.coeffs() *= 1.0 + dev;
    const bool want_ok = std::abs(q.norm() - 1.0) <= 1e-6;
    EXPECT_EQ(validate_motion(skeleton_, m).ok(), want_ok) << dev;
  }
  // Far inside: accepted by the fast pass.
  Motion m = motion_;
  m.rotation(25, 6).coeffs() *= 1.0 + 5e-7;
  EXPECT_TRUE(validate_motion(skeleton_, m).ok());
}

TEST_F(ValidateMotion, SizesAndFrameRateAreChecked) {
  Motion m = motion_;
  m.local_rotations.pop_back();
  EXPECT_FALSE(validate_motion(skeleton_, m).ok());
  m = motion_;
  m.fps = 0.0;
  EXPECT_FALSE(validate_motion(skeleton_, m).ok());
  m = motion_;
  m.joint_translations.pop_back();
  EXPECT_FALSE(validate_motion(skeleton_, m).ok());
  m = motion_;
  m.translation_animated.push_back(0);
  EXPECT_FALSE(validate_motion(skeleton_, m).ok());
  m = motion_;
  m.num_joints += 1;
  EXPECT_FALSE(validate_motion(skeleton_, m).ok());
}

TEST(ValidateMotionEmpty, ZeroFramesIsValid) {
  const Skeleton s = test::make_random_skeleton(2, 3);
  EXPECT_TRUE(validate_motion(s, make_rest_motion(s, 0, 30.0)).ok());
  EXPECT_TRUE(validate_motion(s, make_rest_motion(s, 3, 30.0)).ok());
}

}  // namespace
}  // namespace motionmill
