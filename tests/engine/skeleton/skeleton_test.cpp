#include "engine/skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/skeleton/measure.h"
#include "tests/common/test_util.h"

namespace motionmill {
namespace {

SkeletonDesc small_humanoid() {
  // Y-up: hips at 1.0, legs straight down to the floor, spine up, arms out (T-pose).
  SkeletonDesc d;
  d.name = "small";
  d.joints = {
      {"Hips", "", Vec3(0, 1.0, 0), {}},
      {"LeftUpLeg", "Hips", Vec3(0.1, 0, 0), {}},
      {"LeftLeg", "LeftUpLeg", Vec3(0, -0.5, 0), {}},
      {"LeftFoot", "LeftLeg", Vec3(0, -0.45, 0), Vec3(0, -0.05, 0.1)},
      {"RightUpLeg", "Hips", Vec3(-0.1, 0, 0), {}},
      {"RightLeg", "RightUpLeg", Vec3(0, -0.5, 0), {}},
      {"RightFoot", "RightLeg", Vec3(0, -0.45, 0), Vec3(0, -0.05, 0.1)},
      {"Spine", "Hips", Vec3(0, 0.3, 0), {}},
      {"Head", "Spine", Vec3(0, 0.4, 0), Vec3(0, 0.2, 0)},
      {"LeftArm", "Spine", Vec3(0.2, 0.2, 0), {}},
      {"LeftHand", "LeftArm", Vec3(0.5, 0, 0), {}},
      {"RightArm", "Spine", Vec3(-0.2, 0.2, 0), {}},
      {"RightHand", "RightArm", Vec3(-0.5, 0, 0), {}},
  };
  return d;
}

TEST(Skeleton, BuildsAndAnswersTopologyQueries) {
  Result<Skeleton> s = build_skeleton(small_humanoid());
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->num_joints(), 13);
  EXPECT_EQ(s->parent(0), kNoParent);
  EXPECT_EQ(s->parent(2), 1);
  ASSERT_EQ(s->children(0).size(), 3u);
  EXPECT_EQ(s->children(0)[0], 1);
  EXPECT_EQ(s->children(0)[2], 7);
  EXPECT_EQ(s->find("Head"), 8);
  EXPECT_FALSE(s->find("Tail").has_value());
  EXPECT_EQ(s->leaves(), (std::vector<JointIndex>{3, 6, 8, 10, 12}));
  EXPECT_EQ(s->chain_to(3), (std::vector<JointIndex>{0, 1, 2, 3}));
  EXPECT_TRUE(s->is_ancestor_or_self(0, 12));
  EXPECT_TRUE(s->is_ancestor_or_self(7, 10));
  EXPECT_FALSE(s->is_ancestor_or_self(1, 10));
}

TEST(Skeleton, MeasuresHeightLegLengthAndUpAxis) {
  Result<Skeleton> s = build_skeleton(small_humanoid());
  ASSERT_TRUE(s.ok());
  // Lowest point: foot end site at 1.0 - 0.5 - 0.45 - 0.05 = 0; highest: head top 1.9.
  EXPECT_NEAR(skeleton_height(*s), 1.9, 1e-12);
  EXPECT_NEAR(leg_length(*s), 1.0, 1e-12);
  EXPECT_EQ(pelvis_joint(*s), 0);
  const UpAxisGuess up = guess_up_axis(*s);
  EXPECT_TRUE(up.confident);
  EXPECT_EQ(up.axis, Axis::kY);
  EXPECT_EQ(up.sign, 1);
}

// The all-joints chain lengths equal the per-joint ones, and longest_child follows them.
TEST(Skeleton, LongestChainsMatchThePerJointMeasure) {
  Result<Skeleton> s = build_skeleton(small_humanoid());
  ASSERT_TRUE(s.ok());
  const std::vector<double> chains = longest_chains(*s);
  ASSERT_EQ(chains.size(), static_cast<size_t>(s->num_joints()));
  for (JointIndex j = 0; j < s->num_joints(); ++j)
    EXPECT_DOUBLE_EQ(chains[static_cast<size_t>(j)], longest_chain_below(*s, j)) << s->joint_name(j);
  // From the hips: a leg (0.1 + 0.5 + 0.45 + its 0.11 end site) beats the spine with the
  // arm (0.3 + 0.28 + 0.5); of the two equal legs the first.
  EXPECT_EQ(s->joint_name(longest_child(*s, chains, 0)), "LeftUpLeg");
  EXPECT_EQ(longest_child(*s, chains, *s->find("LeftHand")), kNoParent);
}

// Helper joints beside the body under a static root (as Unreal's ik_foot_root and
// ik_hand_root): the pelvis is still Hips, so the body stands and its legs are its legs.
TEST(Skeleton, HelperJointsAtTheRootDoNotMoveThePelvis) {
  SkeletonDesc d = small_humanoid();
  d.joints[0].parent = "root";
  d.joints.insert(d.joints.begin(), JointDesc{"root", "", Vec3::Zero(), {}});
  d.joints.push_back({"LeftFinger", "LeftHand", Vec3(0.1, 0, 0), {}});
  d.joints.push_back({"RightFinger", "RightHand", Vec3(-0.1, 0, 0), {}});
  d.joints.push_back({"ik_foot_root", "root", Vec3::Zero(), {}});
  d.joints.push_back({"ik_foot_l", "ik_foot_root", Vec3(0.1, 0.05, 0.1), {}});
  d.joints.push_back({"ik_hand_root", "root", Vec3::Zero(), {}});
  d.joints.push_back({"ik_hand_gun", "ik_hand_root", Vec3(-0.8, 1.2, 0), {}});
  Result<Skeleton> s = build_skeleton(d);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->joint_name(pelvis_joint(*s)), "Hips");
  EXPECT_TRUE(rest_pose_stands(*s));
  EXPECT_NEAR(leg_length(*s), 1.0, 1e-12);
  const std::optional<std::array<JointIndex, 2>> legs = leg_branches(*s);
  ASSERT_TRUE(legs.has_value());
  EXPECT_EQ(s->joint_name((*legs)[0]), "LeftUpLeg");
  EXPECT_EQ(s->joint_name((*legs)[1]), "RightUpLeg");
  EXPECT_EQ(guess_up_axis(*s).axis, Axis::kY);
}

// Legs of unequal joint counts (a toe on one foot) are no mirrored pair, and the spine
// with the arms does not hold enough of the body to be taken for a branch beside helpers:
// the pelvis stays the first branching joint, not the joint the arms hang from.
TEST(Skeleton, UnequalLegsLeaveThePelvisAtTheFirstBranch) {
  SkeletonDesc d = small_humanoid();
  d.joints.push_back({"LeftToe", "LeftFoot", Vec3(0, -0.05, 0.1), {}});
  Result<Skeleton> s = build_skeleton(d);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->joint_name(pelvis_joint(*s)), "Hips");
}

// A body whose rest pose lies along +X (every bone along its parent's +X, as LAFAN1's and
// Rokoko's exports keep it): legs 0.1 + 0.45 + 0.42 + 0.15 long, spine with arms longer.
SkeletonDesc lying_humanoid() {
  SkeletonDesc d;
  d.name = "lying";
  d.joints = {
      {"Hips", "", Vec3(0, 0.9, 0), {}},
      {"LeftUpLeg", "Hips", Vec3(0, 0.02, 0.1), {}},
      {"LeftLeg", "LeftUpLeg", Vec3(0.45, 0, 0), {}},
      {"LeftFoot", "LeftLeg", Vec3(0.42, 0, 0), {}},
      {"LeftToe", "LeftFoot", Vec3(0.15, 0, 0), {}},
      {"RightUpLeg", "Hips", Vec3(0, 0.02, -0.1), {}},
      {"RightLeg", "RightUpLeg", Vec3(0.45, 0, 0), {}},
      {"RightFoot", "RightLeg", Vec3(0.42, 0, 0), {}},
      {"RightToe", "RightFoot", Vec3(0.15, 0, 0), {}},
      {"Spine", "Hips", Vec3(0.07, -0.025, 0), {}},
      {"Neck", "Spine", Vec3(0.5, 0, 0), {}},
      {"Head", "Neck", Vec3(0.12, 0, 0), {}},
      {"LeftArm", "Neck", Vec3(0.1, 0, 0.2), {}},
      {"LeftHand", "LeftArm", Vec3(0.6, 0, 0), {}},
  };
  return d;
}

TEST(Skeleton, FindsTheLegsAndTheirChainLength) {
  Result<Skeleton> standing = build_skeleton(small_humanoid());
  Result<Skeleton> lying = build_skeleton(lying_humanoid());
  ASSERT_TRUE(standing.ok() && lying.ok());
  const auto legs = leg_branches(*standing);
  ASSERT_TRUE(legs.has_value());
  EXPECT_EQ((*legs)[0], 1);  // LeftUpLeg
  EXPECT_EQ((*legs)[1], 4);  // RightUpLeg
  // 0.1 + 0.5 + 0.45 + |end site (0, -0.05, 0.1)|, the same on both sides.
  EXPECT_NEAR(leg_chain_length(*standing), 1.05 + std::sqrt(0.0125), 1e-12);
  // Lying: the spine branch (with the arm, 1.40 long) is not paired with a leg.
  const auto lying_legs = leg_branches(*lying);
  ASSERT_TRUE(lying_legs.has_value());
  EXPECT_EQ((*lying_legs)[0], 1);
  EXPECT_EQ((*lying_legs)[1], 5);
  EXPECT_NEAR(leg_chain_length(*lying), std::sqrt(0.0104) + 1.02, 1e-12);
  // One leg only: no pair (the leg, 0.8, and the spine, 1.5, differ by more than a quarter).
  SkeletonDesc one;
  one.joints = {{"Hips", "", Vec3(0, 1, 0), {}},
                {"Spine", "Hips", Vec3(0, 1, 0), {}},
                {"Head", "Spine", Vec3(0, 0.5, 0), {}},
                {"Leg", "Hips", Vec3(0, -0.8, 0), {}}};
  Result<Skeleton> one_leg = build_skeleton(one);
  ASSERT_TRUE(one_leg.ok());
  EXPECT_FALSE(leg_branches(*one_leg).has_value());
}

// Legs pair bone by bone, not by their totals: with one shin 2 cm longer, the spine with an
// arm (1.124 long) is nearer the right leg's total (1.114) than the left leg is (1.094), as
// CMU's spine was with its legs scaled x0.8; only the legs mirror each other.
TEST(Skeleton, LegsPairBoneByBoneNotByTotalLength) {
  SkeletonDesc d;
  d.joints = {
      {"Hips", "", Vec3(0, 1, 0), {}},
      {"Spine", "Hips", Vec3(0, 0.1, 0), {}},
      {"Chest", "Spine", Vec3(0, 0.1, 0), {}},
      {"Shoulder", "Chest", Vec3(-0.1, 0.2, 0), {}},
      {"Arm", "Shoulder", Vec3(-0.3, 0, 0), {}},
      {"Hand", "Arm", Vec3(-0.3, 0, 0), Vec3(-0.1, 0, 0)},
      {"LeftUpLeg", "Hips", Vec3(0.1, -0.05, 0), {}},
      {"LeftLeg", "LeftUpLeg", Vec3(0, -0.45, 0), {}},
      {"LeftFoot", "LeftLeg", Vec3(0, -0.42, 0), Vec3(0, -0.05, 0.1)},
      {"RightUpLeg", "Hips", Vec3(-0.1, -0.05, 0), {}},
      {"RightLeg", "RightUpLeg", Vec3(0, -0.47, 0), {}},
      {"RightFoot", "RightLeg", Vec3(0, -0.42, 0), Vec3(0, -0.05, 0.1)},
  };
  Result<Skeleton> s = build_skeleton(d);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  const auto legs = leg_branches(*s);
  ASSERT_TRUE(legs.has_value());
  EXPECT_EQ(s->joint_name((*legs)[0]), "LeftUpLeg");
  EXPECT_EQ(s->joint_name((*legs)[1]), "RightUpLeg");
  EXPECT_TRUE(rest_pose_stands(*s));
}

TEST(Skeleton, LegLengthOfARestPoseThatDoesNotStand) {
  Result<Skeleton> standing = build_skeleton(small_humanoid());
  Result<Skeleton> lying = build_skeleton(lying_humanoid());
  ASSERT_TRUE(standing.ok() && lying.ok());
  EXPECT_TRUE(rest_pose_stands(*standing));
  EXPECT_NEAR(leg_length(*standing), 1.0, 1e-12);  // the pelvis height, as before
  // Lying along +X, the pelvis is 0.025 above the lowest point (the spine's base); that is
  // no leg length. The legs' bone lengths are.
  EXPECT_FALSE(rest_pose_stands(*lying));
  EXPECT_NEAR(leg_length(*lying), leg_chain_length(*lying), 1e-15);
  // Posed upright (the legs turned down, the spine up: a quarter turn about z each), it
  // stands, with the pelvis at the legs' vertical reach above the toes.
  const Skeleton& s = *lying;
  std::vector<Quat> global(static_cast<size_t>(s.num_joints()), Quat::Identity());
  const Quat down(Eigen::AngleAxisd(-std::numbers::pi / 2, Vec3::UnitZ()));
  const Quat up(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()));
  for (JointIndex j = 1; j < s.num_joints(); ++j) global[static_cast<size_t>(j)] = j < 9 ? down : up;
  std::vector<Vec3> pos(global.size());
  pos[0] = s.offset(0);
  for (JointIndex j = 1; j < s.num_joints(); ++j) {
    const auto p = static_cast<size_t>(s.parent(j));
    pos[static_cast<size_t>(j)] = pos[p] + global[p] * s.offset(j);
  }
  const Stance stance = measure_stance(s, pos, global, Vec3::UnitY());
  EXPECT_TRUE(stance.standing);
  EXPECT_NEAR(stance.height, 0.45 + 0.42 + 0.15 - 0.02, 1e-12);
  // Upside down it does not.
  EXPECT_FALSE(measure_stance(s, pos, global, -Vec3::UnitY()).standing);
}

TEST(Skeleton, GuessesZUp) {
  SkeletonDesc d = small_humanoid();
  for (JointDesc& j : d.joints) {  // rotate +90 deg about x: y -> z
    j.offset = Vec3(j.offset.x(), -j.offset.z(), j.offset.y());
    if (j.end_site) j.end_site = Vec3(j.end_site->x(), -j.end_site->z(), j.end_site->y());
  }
  Result<Skeleton> s = build_skeleton(d);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(guess_up_axis(*s).axis, Axis::kZ);
  EXPECT_EQ(guess_up_axis(*s).sign, 1);
}

struct BadCase {
  const char* what;
  SkeletonDesc desc;
  const char* message;
  const char* joint;
};

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> cases;
  cases.push_back({"empty", {}, "no joints", ""});
  {
    SkeletonDesc d = small_humanoid();
    d.joints[4].name = "LeftUpLeg";
    cases.push_back({"duplicate", d, "duplicate joint name", "LeftUpLeg"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[3].name = "";
    cases.push_back({"empty name", d, "joint 3 has an empty name", ""});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[2].parent = "Knee";
    cases.push_back({"missing parent", d, "parent \"Knee\" does not exist", "LeftLeg"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[2].parent = "Head";
    cases.push_back({"parent after child", d, "listed after its child", "LeftLeg"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[1].parent = "LeftLeg";  // LeftUpLeg <- LeftLeg <- LeftUpLeg
    cases.push_back({"cycle", d, "cycle", "LeftUpLeg"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[5].parent = "RightLeg";
    cases.push_back({"self parent", d, "its own parent", "RightLeg"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[7].parent = "";
    cases.push_back({"second root", d, "a second root", "Spine"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[9].offset.y() = std::numeric_limits<double>::quiet_NaN();
    cases.push_back({"nan offset", d, "offset is not finite", "LeftArm"});
  }
  {
    SkeletonDesc d = small_humanoid();
    d.joints[8].end_site = Vec3(0, std::numeric_limits<double>::infinity(), 0);
    cases.push_back({"inf end site", d, "end site offset is not finite", "Head"});
  }
  return cases;
}

TEST(Skeleton, BuilderRejectsEachBadStructureWithItsMessage) {
  for (const BadCase& c : bad_cases()) {
    Result<Skeleton> s = build_skeleton(c.desc);
    ASSERT_FALSE(s.ok()) << c.what;
    EXPECT_EQ(s.status().code(), ErrorCode::kBadStructure) << c.what;
    EXPECT_NE(s.status().message().find(c.message), std::string::npos)
        << c.what << ": " << s.status().to_string();
    EXPECT_EQ(s.status().context().joint, c.joint) << c.what;
  }
}

TEST(Skeleton, ErrorPrintsJointName) {
  SkeletonDesc d = small_humanoid();
  d.joints[2].parent = "Knee";
  Status st = build_skeleton(d).status();
  EXPECT_EQ(st.to_string(), "error: joint \"LeftLeg\": parent \"Knee\" does not exist");
  EXPECT_EQ(std::move(st).with_file("a.toml").to_string(),
            "a.toml: error: joint \"LeftLeg\": parent \"Knee\" does not exist");
}

TEST(Skeleton, DescRoundTrip) {
  Result<Skeleton> s = build_skeleton(small_humanoid());
  ASSERT_TRUE(s.ok());
  Result<Skeleton> again = build_skeleton(s->to_desc());
  ASSERT_TRUE(again.ok());
  for (JointIndex j = 0; j < s->num_joints(); ++j) {
    EXPECT_EQ(again->joint_name(j), s->joint_name(j));
    EXPECT_EQ(again->parent(j), s->parent(j));
    EXPECT_EQ(again->offset(j), s->offset(j));
    EXPECT_EQ(again->end_site(j), s->end_site(j));
  }
}

}  // namespace
}  // namespace motionmill
