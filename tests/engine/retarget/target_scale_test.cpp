// [target.scale]: which bones each group / joint scales, precedence, errors.

#include "engine/retarget/target_scale.h"

#include <gtest/gtest.h>

#include "tests/engine/retarget/humanoid_fixture.h"

namespace motionmill {
namespace {

// Factor applied to offset j (the bone ending at j) of `scaled` relative to `ref`.
double factor(const Skeleton& ref, const Skeleton& scaled, const std::string& joint) {
  const JointIndex j = *ref.find(joint);
  return scaled.offset(j).norm() / ref.offset(j).norm();
}

TEST(ScaleSkeleton, GroupsScaleTheirBonesOnly) {
  const Skeleton ref = test::make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"arms", 1.4}, {"legs", 0.8}};
  Result<Skeleton> s = scale_skeleton(ref, nullptr, spec);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->name(), "humanoid_scaled");
  for (const char* side : {"Left", "Right"}) {
    const std::string p = side;
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "LowerArm"), 1.4);  // bone of UpperArm
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "Hand"), 1.4);      // bone of LowerArm
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "UpperArm"), 1.0);  // clavicle (bone of Shoulder)
    EXPECT_NEAR(s->end_site(*ref.find(p + "Hand"))->norm(), 0.08, 1e-15);  // hand not in arms
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "LowerLeg"), 0.8);
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "Foot"), 0.8);
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "Toes"), 1.0);
    EXPECT_DOUBLE_EQ(factor(ref, *s, p + "UpperLeg"), 1.0);  // bone of Hips
  }
  EXPECT_DOUBLE_EQ(factor(ref, *s, "Spine"), 1.0);
  // The rest pose still stands on y = 0: shorter legs lower the Hips by 0.2 * 0.82.
  EXPECT_NEAR(s->offset(0).y(), 0.93 - 0.2 * 0.82, 1e-12);
  // Leg length: that height plus what the thigh and shin (0.01 off vertical each) lose to slant.
  const double slant = std::hypot(0.42, 0.01) - 0.42 + std::hypot(0.40, 0.01) - 0.40;
  EXPECT_NEAR(leg_length(*s), 0.93 - 0.2 * 0.82 + 0.8 * slant, 1e-12);
}

TEST(ScaleSkeleton, SpineNeckHeadHandsFeetAndDefault) {
  const Skeleton ref = test::make_humanoid();
  ScaleSpec spec;
  spec.default_factor = 2.0;
  spec.entries = {{"spine", 1.1}, {"neck", 1.2}, {"head", 1.3}, {"hands", 1.5}, {"feet", 0.5}};
  Result<Skeleton> s = scale_skeleton(ref, nullptr, spec);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_DOUBLE_EQ(factor(ref, *s, "Spine"), 1.1);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "Chest"), 1.1);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "Neck"), 1.1);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "Head"), 1.2);
  EXPECT_NEAR(s->end_site(*ref.find("Head"))->norm(), 0.15 * 1.3, 1e-15);
  EXPECT_NEAR(s->end_site(*ref.find("LeftHand"))->norm(), 0.08 * 1.5, 1e-15);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "LeftToes"), 0.5);
  EXPECT_NEAR(s->end_site(*ref.find("RightToes"))->norm(), 0.05 * 0.5, 1e-15);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "LeftShoulder"), 2.0);  // bone of Chest: default
  EXPECT_DOUBLE_EQ(factor(ref, *s, "LeftUpperLeg"), 2.0);
}

TEST(ScaleSkeleton, JointNameWinsOverItsGroupWhateverTheOrder) {
  const Skeleton ref = test::make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"LeftLowerArm", 1.2}, {"arms", 1.4}};
  Result<Skeleton> s = scale_skeleton(ref, nullptr, spec);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_DOUBLE_EQ(factor(ref, *s, "LeftHand"), 1.2);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "LeftLowerArm"), 1.4);
  EXPECT_DOUBLE_EQ(factor(ref, *s, "RightHand"), 1.4);
}

TEST(ScaleSkeleton, GroupsThroughARig) {
  SkeletonDesc d = test::humanoid_desc();
  for (JointDesc& j : d.joints) {
    j.name = "b_" + j.name;
    if (!j.parent.empty()) j.parent = "b_" + j.parent;
  }
  const Skeleton ref = test::build_or_die(d);
  ScaleSpec spec;
  spec.entries = {{"arms", 1.4}};
  Result<Skeleton> no_rig = scale_skeleton(ref, nullptr, spec);
  ASSERT_FALSE(no_rig.ok());
  EXPECT_NE(no_rig.status().message().find("group \"arms\" needs canonical names: give a source rig"),
            std::string::npos)
      << no_rig.status().message();
  Rig rig;
  rig.name = "b";
  for (const char* key : {"LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm", "LeftHand"})
    rig.map.emplace_back(key, std::string("b_") + key);
  Result<Skeleton> s = scale_skeleton(ref, &rig, spec);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_DOUBLE_EQ(factor(ref, *s, "b_LeftHand"), 1.4);
  // A rig key names its joint too.
  spec.entries = {{"LeftHand", 3.0}};
  s = scale_skeleton(ref, &rig, spec);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_NEAR(s->end_site(*ref.find("b_LeftHand"))->norm(), 0.24, 1e-15);
}

TEST(ScaleSkeleton, RejectsUnknownNamesAndBadFactors) {
  const Skeleton ref = test::make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"LeftForeArm", 1.2}};
  Result<Skeleton> s = scale_skeleton(ref, nullptr, spec);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), ErrorCode::kConfig);
  EXPECT_NE(s.status().message().find("closest: LeftLowerArm"), std::string::npos) << s.status().message();
  spec.entries = {{"armss", 1.2}};
  s = scale_skeleton(ref, nullptr, spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("closest: arms"), std::string::npos) << s.status().message();
  spec.entries = {{"arms", -1.0}};
  s = scale_skeleton(ref, nullptr, spec);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("positive and finite"), std::string::npos);
  spec.entries.clear();
  spec.default_factor = std::nan("");
  EXPECT_FALSE(scale_skeleton(ref, nullptr, spec).ok());
}

}  // namespace
}  // namespace motionmill
