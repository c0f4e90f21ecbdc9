// Joint mapping through rigs: pairing by shared keys, closest-name suggestions, structural
// errors (nothing mapped, crossed mapping).

#include "engine/rig/mapping.h"

#include <gtest/gtest.h>

#include "tests/engine/retarget/humanoid_fixture.h"

namespace motionmill {
namespace {

// A CMU-named arm-and-leg skeleton called "walk".
Skeleton make_cmu_like() {
  SkeletonDesc d;
  d.name = "walk";
  d.joints = {{"Hips", "", Vec3(0, 1, 0), {}},          {"LowerBack", "Hips", Vec3(0, 0.1, 0), {}},
              {"LeftArm", "LowerBack", Vec3(0.2, 0.3, 0), {}}, {"LeftForeArm", "LeftArm", Vec3(0.3, 0, 0), {}},
              {"LeftHand", "LeftForeArm", Vec3(0.25, 0, 0), {}}, {"LeftUpLeg", "Hips", Vec3(0.1, -0.1, 0), {}},
              {"LeftLeg", "LeftUpLeg", Vec3(0, -0.4, 0), {}}};
  return test::build_or_die(d);
}

Rig cmu_rig() {
  Rig rig;
  rig.name = "cmu";
  rig.map = {{"Hips", "Hips"},           {"Spine", "LowerBack"},       {"LeftUpperArm", "LeftArm"},
             {"LeftLowerArm", "LeftForeArm"}, {"LeftHand", "LeftHand"}, {"LeftUpperLeg", "LeftUpLeg"},
             {"LeftLowerLeg", "LeftLeg"}};
  return rig;
}

TEST(MapJoints, NoRigsPairsIdenticalNames) {
  const Skeleton a = test::make_humanoid(), b = test::make_humanoid(true);
  Result<JointMapping> m = map_joints(a, nullptr, b, nullptr);
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  EXPECT_EQ(m->reference_of_target[0], kNoParent);  // "Root" exists only on the target
  EXPECT_EQ(m->canonical_of_target[0], "");
  for (JointIndex k = 1; k < b.num_joints(); ++k) {
    EXPECT_EQ(m->reference_of_target[static_cast<size_t>(k)], k - 1);
    EXPECT_EQ(m->canonical_of_target[static_cast<size_t>(k)], b.joint_name(k));
  }
  EXPECT_EQ(m->num_mapped(), a.num_joints());
}

// Two bodies with a joint "Root" above "Hips": on one it sits on the floor (Unreal's static
// root), on the other on the hips (sst20's moving root, the pelvis at offset 0). Paired,
// the floor root would be put on the hips and the body a pelvis height up; it is left
// unmapped either way round, and the pelvis carries the body. Two bodies whose roots sit
// alike keep the pair.
TEST(MapJoints, ARootOnTheFloorDoesNotFollowARootOnTheHips) {
  const Skeleton floor_root = test::make_humanoid(true);
  SkeletonDesc d = test::humanoid_desc(true);
  d.joints[0].offset = Vec3(0, 0.93, 0);
  d.joints[1].offset = Vec3::Zero();
  const Skeleton hips_root = test::build_or_die(d);
  for (const auto& [reference, target] : {std::pair{&hips_root, &floor_root}, std::pair{&floor_root, &hips_root}}) {
    Result<JointMapping> m = map_joints(*reference, nullptr, *target, nullptr);
    ASSERT_TRUE(m.ok()) << m.status().to_string();
    EXPECT_FALSE(m->is_mapped(0)) << "onto " << target->name();
    EXPECT_EQ(m->canonical_of_target[0], "");
    EXPECT_EQ(m->reference_of_target[1], 1);  // Hips
    EXPECT_EQ(m->num_mapped(), target->num_joints() - 1);
  }
  for (const Skeleton* body : {&hips_root, &floor_root}) {
    Result<JointMapping> m = map_joints(*body, nullptr, *body, nullptr);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(m->reference_of_target[0], 0) << body->name();
  }
}

TEST(MapJoints, OneRigUsesTheOtherSidesNames) {
  const Skeleton cmu = make_cmu_like(), human = test::make_humanoid();
  const Rig rig = cmu_rig();
  Result<JointMapping> m = map_joints(cmu, &rig, human, nullptr);
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  EXPECT_EQ(m->num_mapped(), 7);
  EXPECT_EQ(m->reference_of_target[static_cast<size_t>(*human.find("LeftLowerArm"))], *cmu.find("LeftForeArm"));
  EXPECT_EQ(m->canonical_of_target[static_cast<size_t>(*human.find("LeftLowerArm"))], "LeftLowerArm");
  EXPECT_EQ(m->reference_of_target[static_cast<size_t>(*human.find("Chest"))], kNoParent);
  // Reverse direction: the rig on the target side.
  Result<JointMapping> back = map_joints(human, nullptr, cmu, &rig);
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_EQ(back->reference_of_target[static_cast<size_t>(*cmu.find("LowerBack"))], *human.find("Spine"));
}

TEST(MapJoints, TwoRigsPairThroughSharedKeys) {
  const Skeleton cmu = make_cmu_like();
  SkeletonDesc d = cmu.to_desc();
  d.name = "other";
  for (JointDesc& j : d.joints) {
    j.name = "x_" + j.name;
    if (!j.parent.empty()) j.parent = "x_" + j.parent;
  }
  const Skeleton other = test::build_or_die(d);
  const Rig a = cmu_rig();
  Rig b = cmu_rig();
  b.name = "other";
  for (auto& [key, name] : b.map) name = "x_" + name;
  b.map.pop_back();  // "LeftLowerLeg" only on one side
  Result<JointMapping> m = map_joints(cmu, &a, other, &b);
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  EXPECT_EQ(m->num_mapped(), 6);
  for (JointIndex k = 0; k < 6; ++k) EXPECT_EQ(m->reference_of_target[static_cast<size_t>(k)], k);
  EXPECT_EQ(m->reference_of_target[6], kNoParent);
}

TEST(MapJoints, RigNamingMissingJointSuggestsClosestNames) {
  const Skeleton cmu = make_cmu_like(), human = test::make_humanoid();
  Rig rig = cmu_rig();
  rig.map[2].second = "LeftArmm";
  Result<JointMapping> m = map_joints(cmu, &rig, human, nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(m.status().message().find(
                "rig \"cmu\": LeftUpperArm = \"LeftArmm\": no such joint in skeleton \"walk\" (closest: LeftArm"),
            std::string::npos)
      << m.status().message();
  EXPECT_EQ(m.status().context().joint, "LeftArmm");
}

// Exporters number the namespace per character (mixamorig:, mixamorig1:, ...): a rig entry
// finds its joint up to the prefix when exactly one joint matches, and names the problem
// when two do.
TEST(MapJoints, RigEntryFindsAJointUpToItsNamespacePrefix) {
  SkeletonDesc d;
  d.name = "character";
  d.joints = {{"mixamorig1:Hips", "", Vec3(0, 1, 0), {}},
              {"mixamorig1:LeftUpLeg", "mixamorig1:Hips", Vec3(0.1, 0, 0), {}},
              {"mixamorig1:LeftLeg", "mixamorig1:LeftUpLeg", Vec3(0, -0.45, 0), {}},
              {"LeftFoot", "mixamorig1:LeftLeg", Vec3(0, -0.42, 0), {}}};
  const Skeleton s = test::build_or_die(d);
  Rig rig;
  rig.name = "mixamo";
  rig.map = {{"Hips", "mixamorig:Hips"},
             {"LeftUpperLeg", "mixamorig:LeftUpLeg"},
             {"LeftLowerLeg", "mixamorig:LeftLeg"},
             {"LeftFoot", "mixamorig:LeftFoot"}};
  Result<std::vector<std::pair<std::string, JointIndex>>> keys = canonical_joints(s, &rig);
  ASSERT_TRUE(keys.ok()) << keys.status().to_string();
  ASSERT_EQ(keys->size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ((*keys)[i].second, static_cast<JointIndex>(i)) << (*keys)[i].first;

  d.joints.push_back({"other:LeftFoot", "mixamorig1:Hips", Vec3(-0.1, 0, 0), {}});  // now two match
  const Skeleton two = test::build_or_die(d);
  Result<std::vector<std::pair<std::string, JointIndex>>> ambiguous = canonical_joints(two, &rig);
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_NE(ambiguous.status().message().find("2 match it up to their namespace prefix (LeftFoot, other:LeftFoot)"),
            std::string::npos)
      << ambiguous.status().to_string();
}

TEST(MapJoints, RejectsDuplicateKey) {
  const Skeleton cmu = make_cmu_like(), human = test::make_humanoid();
  Rig rig = cmu_rig();
  rig.map.push_back({"Hips", "LowerBack"});
  Result<JointMapping> m = map_joints(cmu, &rig, human, nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("key Hips is listed twice"), std::string::npos) << m.status().message();
}

TEST(MapJoints, RejectsMappingThatMapsNothing) {
  const Skeleton cmu = make_cmu_like(), human = test::make_humanoid();
  Result<JointMapping> m = map_joints(cmu, nullptr, test::make_random_skeleton(3, 5), nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), ErrorCode::kBadStructure);
  EXPECT_NE(m.status().message().find("maps nothing"), std::string::npos);
}

TEST(MapJoints, RejectsCrossedMapping) {
  const Skeleton cmu = make_cmu_like(), human = test::make_humanoid();
  Rig rig = cmu_rig();
  // LeftUpperLeg -> LeftArm and LeftUpperArm -> LeftUpLeg: the human's LeftLowerArm then
  // follows LeftForeArm, which is not below the reference joint its ancestor follows.
  rig.map[2].second = "LeftUpLeg";
  rig.map[5].second = "LeftArm";
  Result<JointMapping> m = map_joints(cmu, &rig, human, nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), ErrorCode::kBadStructure);
  EXPECT_NE(m.status().message().find("crossed mapping"), std::string::npos) << m.status().message();
}

TEST(ClosestNames, RanksByEditDistanceAndCutsFarNames) {
  const std::vector<std::string> names = {"LeftArm", "LeftForeArm", "RightArm", "Head", "LeftLeg"};
  const std::vector<std::string> near = closest_names("leftarm", names);
  ASSERT_FALSE(near.empty());
  EXPECT_EQ(near[0], "LeftArm");
  EXPECT_LE(near.size(), 3u);
  EXPECT_TRUE(closest_names("Spine", names).empty() || closest_names("Spine", names)[0] != "LeftForeArm");
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("ABC", "abc"), 0);
  EXPECT_EQ(closest_names("Hed", names, 1), std::vector<std::string>{"Head"});
}

}  // namespace
}  // namespace motionmill
