// Naming a humanoid from its hierarchy and keywords when no preset fits: the canonical
// humanoid renamed the way seven exporters name their joints must come back with every
// joint under its canonical key; names that mark no side, or a body without arms, give
// nothing.

#include "engine/rig/humanoid_inference.h"

#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <map>
#include <string>

#include "engine/rig/mapping.h"
#include "engine/rig/rig_inference.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/builtin_rigs.h"
#include "tests/engine/retarget/humanoid_fixture.h"

namespace motionmill {
namespace {

using Rename = std::function<std::string(const std::string& canonical)>;

// Body-part names of one exporter for the canonical humanoid's joints: `left`/`right` make
// the sided name from the part.
Rename naming(std::map<std::string, std::string> parts,
              std::function<std::string(const std::string&)> left,
              std::function<std::string(const std::string&)> right) {
  return [=](const std::string& canonical) {
    for (const auto& [side, make] :
         {std::pair{std::string("Left"), left}, std::pair{std::string("Right"), right}})
      if (canonical.rfind(side, 0) == 0) return make(parts.at(canonical.substr(side.size())));
    return parts.at(canonical);
  };
}

std::map<std::string, Rename> namings() {
  std::map<std::string, Rename> out;
  out["biped"] = naming(
      {{"Hips", "Bip01 Pelvis"},
       {"Spine", "Bip01 Spine"},
       {"Chest", "Bip01 Spine1"},
       {"Neck", "Bip01 Neck"},
       {"Head", "Bip01 Head"},
       {"Shoulder", "Clavicle"},
       {"UpperArm", "UpperArm"},
       {"LowerArm", "Forearm"},
       {"Hand", "Hand"},
       {"UpperLeg", "Thigh"},
       {"LowerLeg", "Calf"},
       {"Foot", "Foot"},
       {"Toes", "Toe0"}},
      [](const std::string& p) { return "Bip01 L " + p; },
      [](const std::string& p) { return "Bip01 R " + p; });
  out["smpl"] = naming(
      {{"Hips", "Pelvis"},
       {"Spine", "Spine1"},
       {"Chest", "Spine2"},
       {"Neck", "Neck"},
       {"Head", "Head"},
       {"Shoulder", "Collar"},
       {"UpperArm", "Shoulder"},
       {"LowerArm", "Elbow"},
       {"Hand", "Wrist"},
       {"UpperLeg", "Hip"},
       {"LowerLeg", "Knee"},
       {"Foot", "Ankle"},
       {"Toes", "Foot"}},
      [](const std::string& p) { return "L_" + p; }, [](const std::string& p) { return "R_" + p; });
  // Rigify's deform bones: the neck and head are spine.004 and spine.005 (no keyword).
  out["rigify"] = naming(
      {{"Hips", "DEF-pelvis"},
       {"Spine", "DEF-spine.001"},
       {"Chest", "DEF-spine.003"},
       {"Neck", "DEF-spine.004"},
       {"Head", "DEF-spine.005"},
       {"Shoulder", "DEF-shoulder"},
       {"UpperArm", "DEF-upper_arm"},
       {"LowerArm", "DEF-forearm"},
       {"Hand", "DEF-hand"},
       {"UpperLeg", "DEF-thigh"},
       {"LowerLeg", "DEF-shin"},
       {"Foot", "DEF-foot"},
       {"Toes", "DEF-toe"}},
      [](const std::string& p) { return p + ".L"; }, [](const std::string& p) { return p + ".R"; });
  out["daz"] = naming(
      {{"Hips", "hip"},
       {"Spine", "abdomen"},
       {"Chest", "chest"},
       {"Neck", "neck"},
       {"Head", "head"},
       {"Shoulder", "Collar"},
       {"UpperArm", "Shldr"},
       {"LowerArm", "ForeArm"},
       {"Hand", "Hand"},
       {"UpperLeg", "Thigh"},
       {"LowerLeg", "Shin"},
       {"Foot", "Foot"},
       {"Toes", "Toe"}},
      [](const std::string& p) { return "l" + p; }, [](const std::string& p) { return "r" + p; });
  out["suffix"] = naming(
      {{"Hips", "Hips"},
       {"Spine", "Spine"},
       {"Chest", "Chest"},
       {"Neck", "Neck"},
       {"Head", "Head"},
       {"Shoulder", "Shoulder"},
       {"UpperArm", "UpperArm"},
       {"LowerArm", "LowerArm"},
       {"Hand", "Hand"},
       {"UpperLeg", "UpperLeg"},
       {"LowerLeg", "LowerLeg"},
       {"Foot", "Foot"},
       {"Toes", "Toes"}},
      [](const std::string& p) { return p + "_L"; }, [](const std::string& p) { return p + "_R"; });
  out["camel_suffix"] = naming(
      {{"Hips", "Pelvis"},
       {"Spine", "Waist"},
       {"Chest", "Chest"},
       {"Neck", "Neck"},
       {"Head", "Head"},
       {"Shoulder", "Clavicle"},
       {"UpperArm", "UpperArm"},
       {"LowerArm", "ForeArm"},
       {"Hand", "Hand"},
       {"UpperLeg", "Thigh"},
       {"LowerLeg", "Shin"},
       {"Foot", "Foot"},
       {"Toes", "Toe"}},
      [](const std::string& p) { return p + "L"; }, [](const std::string& p) { return p + "R"; });
  // MotionBuilder's HumanIK names under a character prefix that is no namespace.
  out["humanik"] = naming(
      {{"Hips", "Character1_Hips"},
       {"Spine", "Character1_Spine"},
       {"Chest", "Character1_Spine1"},
       {"Neck", "Character1_Neck"},
       {"Head", "Character1_Head"},
       {"Shoulder", "Shoulder"},
       {"UpperArm", "Arm"},
       {"LowerArm", "ForeArm"},
       {"Hand", "Hand"},
       {"UpperLeg", "UpLeg"},
       {"LowerLeg", "Leg"},
       {"Foot", "Foot"},
       {"Toes", "ToeBase"}},
      [](const std::string& p) { return "Character1_Left" + p; },
      [](const std::string& p) { return "Character1_Right" + p; });
  return out;
}

Skeleton renamed(const Rename& rename) {
  SkeletonDesc d = test::humanoid_desc();
  for (JointDesc& j : d.joints) {
    j.name = rename(j.name);
    if (!j.parent.empty()) j.parent = rename(j.parent);
  }
  return test::build_or_die(d);
}

TEST(HumanoidInference, SevenNamingStylesComeBackCanonical) {
  const Skeleton canonical = test::make_humanoid();
  for (const auto& [style, rename] : namings()) {
    SCOPED_TRACE(style);
    const Skeleton body = renamed(rename);
    const std::optional<Rig> rig = infer_humanoid_rig(body);
    ASSERT_TRUE(rig.has_value());
    std::map<std::string, std::string> got(rig->map.begin(), rig->map.end());
    EXPECT_EQ(got.size(), rig->map.size()) << "a key named twice";
    EXPECT_EQ(got.size(), static_cast<size_t>(canonical.num_joints()));
    for (JointIndex j = 0; j < canonical.num_joints(); ++j) {
      const std::string& key = canonical.joint_name(j);
      EXPECT_EQ(got[key], rename(key)) << key;
    }
  }
}

TEST(HumanoidInference, SidesAndParts) {
  struct Case {
    const char* name;
    BodySide side;
    const char* part;
  };
  for (const Case& c : {Case{"mixamorig:LeftUpLeg", BodySide::kLeft, "upleg"},
                        Case{"Bip01 R Forearm", BodySide::kRight, "bip01forearm"},
                        Case{"L_Knee", BodySide::kLeft, "knee"},
                        Case{"thigh_r", BodySide::kRight, "thigh"},
                        Case{"DEF-upper_arm.L", BodySide::kLeft, "defupperarm"},
                        Case{"lShldr", BodySide::kLeft, "shldr"},
                        Case{"RHipJoint", BodySide::kRight, "hipjoint"},
                        Case{"RIGHTHAND", BodySide::kRight, "hand"},
                        Case{"LowerLeg_L", BodySide::kLeft, "lowerleg"},
                        Case{"Root", BodySide::kNone, "root"},
                        Case{"LowerBack", BodySide::kNone, "lowerback"},
                        Case{"ROOT", BodySide::kNone, "root"},
                        Case{"Left_Hand_R", BodySide::kNone, "hand"},
                        Case{"Ribcage", BodySide::kNone, "ribcage"},
                        Case{"lfemur", BodySide::kLeft, "femur"},
                        Case{"rhipjoint", BodySide::kRight, "hipjoint"},
                        Case{"radius", BodySide::kNone, "radius"},
                        Case{"lowerneck", BodySide::kNone, "lowerneck"},
                        Case{"ThighL", BodySide::kLeft, "thigh"},
                        Case{"ForeArmR", BodySide::kRight, "forearm"},
                        Case{"HEAD", BodySide::kNone, "head"}}) {
    EXPECT_EQ(side_of_name(c.name), c.side) << c.name;
    EXPECT_EQ(part_of_name(c.name), c.part) << c.name;
  }
}

TEST(HumanoidInference, NamesWithoutSidesOrABodyWithoutArmsGiveNothing) {
  SkeletonDesc d = test::humanoid_desc();
  std::map<std::string, std::string> opaque;
  for (const JointDesc& j : d.joints) opaque[j.name] = "bone" + std::to_string(opaque.size());
  EXPECT_FALSE(
      infer_humanoid_rig(renamed([&opaque](const std::string& name) { return opaque.at(name); })));
  std::erase_if(d.joints, [](const JointDesc& j) {
    return j.name.find("Arm") != std::string::npos || j.name.find("Hand") != std::string::npos ||
           j.name.find("Shoulder") != std::string::npos;
  });
  EXPECT_FALSE(infer_humanoid_rig(test::build_or_die(d)));
}

TEST(HumanoidInference, ExtraJointsAndTipsTakeNoKey) {
  // CMU-style: a hip bone above each thigh, two necks, *_End tips and a twist bone beside
  // the forearm.
  SkeletonDesc d = test::humanoid_desc();
  const auto insert_above = [&d](const std::string& child, const std::string& name) {
    for (size_t i = 0; i < d.joints.size(); ++i) {
      if (d.joints[i].name != child) continue;
      JointDesc above{name, d.joints[i].parent, d.joints[i].offset * 0.5, std::nullopt};
      d.joints[i].parent = name;
      d.joints[i].offset *= 0.5;
      d.joints.insert(d.joints.begin() + static_cast<long>(i), above);
      return;
    }
  };
  insert_above("LeftUpperLeg", "LHipJoint");
  insert_above("RightUpperLeg", "RHipJoint");
  insert_above("Head", "Neck1");
  d.joints.push_back({"LeftToes_End", "LeftToes", Vec3(0, 0, 0.05), std::nullopt});
  d.joints.push_back({"HeadTop_End", "Head", Vec3(0, 0.15, 0), std::nullopt});
  d.joints.push_back({"LeftForeArmTwist", "LeftLowerArm", Vec3(0.1, 0, 0), std::nullopt});
  const Skeleton body = test::build_or_die(d);
  const std::optional<Rig> rig = infer_humanoid_rig(body);
  ASSERT_TRUE(rig.has_value());
  const std::map<std::string, std::string> got(rig->map.begin(), rig->map.end());
  EXPECT_EQ(got.at("LeftUpperLeg"), "LeftUpperLeg");
  EXPECT_EQ(got.at("RightUpperLeg"), "RightUpperLeg");
  EXPECT_EQ(got.at("Neck"), "Neck");
  EXPECT_EQ(got.at("Head"), "Head");
  EXPECT_EQ(got.at("LeftToes"), "LeftToes");
  EXPECT_EQ(got.at("LeftHand"), "LeftHand");
  EXPECT_EQ(got.size(), 21u);
}

// Biped hangs the clavicles on its neck joint: that joint tops the spine keys, so the
// mapping with a body whose clavicles hang on the chest does not cross.
TEST(HumanoidInference, ClaviclesOnTheNeckMakeItTheUpperChest) {
  SkeletonDesc d = test::humanoid_desc();
  for (JointDesc& j : d.joints)
    if (j.name == "LeftShoulder" || j.name == "RightShoulder") j.parent = "Neck";
  const Skeleton body = test::build_or_die(d);
  const std::optional<Rig> rig = infer_humanoid_rig(body);
  ASSERT_TRUE(rig.has_value());
  const std::map<std::string, std::string> got(rig->map.begin(), rig->map.end());
  EXPECT_EQ(got.at("Spine"), "Spine");
  EXPECT_EQ(got.at("Chest"), "Chest");
  EXPECT_EQ(got.at("UpperChest"), "Neck");
  EXPECT_EQ(got.count("Neck"), 0u);
  EXPECT_EQ(got.at("Head"), "Head");
  const Skeleton canonical = test::make_humanoid();
  const Result<JointMapping> mapping = map_joints(canonical, nullptr, body, &*rig);
  ASSERT_TRUE(mapping.ok()) << mapping.status().to_string();
  EXPECT_EQ(mapping->num_mapped(), 20);
}

// The real fixtures all fit a shipped preset; named from their hierarchies instead, they
// must agree with the preset on every body key both name (a check of the rules against
// eight real exporters' rigs, presets written by hand).
TEST(HumanoidInference, AgreesWithThePresetsOnTheRealFixtures) {
  const Result<std::vector<Rig>> presets = io::builtin_rigs();
  ASSERT_TRUE(presets.ok()) << presets.status().to_string();
  const std::vector<std::string> files = test::bvh_fixture_files();
  if (files.empty()) GTEST_SKIP() << "no BVH fixtures";
  int named = 0;
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    Result<io::BvhData> bvh = io::read_bvh(path);
    ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
    const std::optional<InferredRig> preset = infer_preset(bvh->skeleton, *presets);
    const std::optional<Rig> guessed = infer_humanoid_rig(bvh->skeleton);
    if (!preset || !guessed) continue;
    ++named;
    const std::map<std::string, std::string> by_preset(preset->rig.map.begin(),
                                                       preset->rig.map.end());
    for (const auto& [key, joint] : guessed->map) {
      const auto it = by_preset.find(key);
      if (it != by_preset.end()) {
        EXPECT_EQ(joint, it->second) << key << " (preset " << preset->rig.name << ")";
      }
    }
    std::cout << path.substr(path.find_last_of('/') + 1) << ": " << guessed->map.size()
              << " keys\n";
  }
  EXPECT_GE(named, 10);
}

TEST(HumanoidInference, InferRigFallsBackToItWhenNoPresetFits) {
  const Skeleton body = renamed(namings().at("biped"));
  const std::optional<InferredRig> inferred = infer_rig(body, std::span<const Rig>());
  ASSERT_TRUE(inferred.has_value());
  EXPECT_TRUE(inferred->from_hierarchy);
  EXPECT_EQ(inferred->matched, 21);
  EXPECT_NE(inferred->describe().find("humanoid (21 joints named from the hierarchy"),
            std::string::npos);
  EXPECT_FALSE(infer_preset(body, std::span<const Rig>()).has_value());
}

}  // namespace
}  // namespace motionmill
