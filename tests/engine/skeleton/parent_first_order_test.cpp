// parent_first_order: any listing of a tree -> root first, parents before children,
// the given order kept where it works; malformed trees rejected naming the joint.

#include "engine/skeleton/parent_first_order.h"

#include <gtest/gtest.h>

#include "engine/skeleton/skeleton.h"

namespace motionmill {
namespace {

SkeletonDesc tree(const std::vector<std::pair<std::string, std::string>>& joints) {
  SkeletonDesc d;
  for (const auto& [name, parent] : joints) d.joints.push_back({name, parent, Vec3(0, 1, 0), {}});
  return d;
}

TEST(ParentFirstOrder, AnOrderedListComesBackAsItIs) {
  const SkeletonDesc d = tree({{"Hips", ""}, {"LeftLeg", "Hips"}, {"Spine", "Hips"}, {"LeftFoot", "LeftLeg"}});
  Result<std::vector<size_t>> order = parent_first_order(d);
  ASSERT_TRUE(order.ok()) << order.status().to_string();
  EXPECT_EQ(*order, (std::vector<size_t>{0, 1, 2, 3}));
}

TEST(ParentFirstOrder, KinectOrderPutsSpineShoulderBeforeTheNeck) {
  // Kinect v2's first joints and joint 20 (SpineShoulder), in the SDK's order.
  const SkeletonDesc d = tree({{"SpineBase", ""},
                               {"SpineMid", "SpineBase"},
                               {"Neck", "SpineShoulder"},
                               {"Head", "Neck"},
                               {"ShoulderLeft", "SpineShoulder"},
                               {"HipLeft", "SpineBase"},
                               {"SpineShoulder", "SpineMid"}});
  Result<std::vector<size_t>> order = parent_first_order(d);
  ASSERT_TRUE(order.ok()) << order.status().to_string();
  EXPECT_EQ(*order, (std::vector<size_t>{0, 1, 5, 6, 2, 3, 4}));
  EXPECT_TRUE(build_skeleton(reordered(d, *order)).ok());
  // A root listed last, every child before its parent.
  const SkeletonDesc reversed = tree({{"Foot", "Leg"}, {"Leg", "Hips"}, {"Hips", ""}});
  Result<std::vector<size_t>> back = parent_first_order(reversed);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, (std::vector<size_t>{2, 1, 0}));
}

TEST(ParentFirstOrder, MalformedTreesAreRejectedNamingTheJoint) {
  const auto fails_at = [](const SkeletonDesc& d, const std::string& joint, const std::string& words) {
    Result<std::vector<size_t>> r = parent_first_order(d);
    if (r.ok()) return ::testing::AssertionFailure() << "accepted";
    if (r.status().context().joint != joint || r.status().message().find(words) == std::string::npos)
      return ::testing::AssertionFailure() << r.status().to_string();
    return ::testing::AssertionSuccess();
  };
  EXPECT_TRUE(fails_at(tree({{"A", ""}, {"B", ""}}), "B", "a second root"));
  EXPECT_TRUE(fails_at(tree({{"A", "B"}, {"B", "A"}}), "A", "no root"));
  EXPECT_TRUE(fails_at(tree({{"A", ""}, {"B", "Nowhere"}}), "B", "parent \"Nowhere\" does not exist"));
  EXPECT_TRUE(fails_at(tree({{"A", ""}, {"B", "C"}, {"C", "B"}}), "B", "parent cycle"));
  EXPECT_FALSE(parent_first_order(SkeletonDesc{}).ok());
}

}  // namespace
}  // namespace motionmill
