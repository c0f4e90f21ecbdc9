#include "io/config/skeleton_file.h"

#include <gtest/gtest.h>

#include <map>
#include <optional>

#include "engine/rig/rig_inference.h"
#include "engine/skeleton/measure.h"
#include "io/config/builtin_rigs.h"
#include "tests/common/test_util.h"
#include "tests/io/config/config_test_util.h"

namespace motionmill::io {
namespace {

using test::failed_at;

constexpr const char* kRobot = R"(name = "robot"
up_axis = "z"

[[joint]]
name = "Hips"
parent = ""
offset = [0.0, 0.0, 90.0]

[[joint]]
name = "Spine"
parent = "Hips"
offset = [0, 0, 10]

[[joint]]
name = "Head"
parent = "Spine"
offset = [0.0, 1.5, 30.25]
end_site = [0, 0, 12]
)";

TEST(SkeletonFile, ParsesTheDesignExample) {
  Result<SkeletonDesc> d = parse_skeleton_file(kRobot, "robot.toml");
  ASSERT_TRUE(d.ok()) << d.status().to_string();
  EXPECT_EQ(d->name, "robot");
  EXPECT_EQ(d->up_axis, Axis::kZ);
  ASSERT_EQ(d->joints.size(), 3u);
  EXPECT_EQ(d->joints[0].parent, "");
  EXPECT_EQ(d->joints[1].parent, "Hips");
  EXPECT_EQ(d->joints[1].offset, Vec3(0, 0, 10));  // integers are fine
  EXPECT_EQ(d->joints[2].offset, Vec3(0, 1.5, 30.25));
  EXPECT_FALSE(d->joints[1].end_site.has_value());
  ASSERT_TRUE(d->joints[2].end_site.has_value());
  EXPECT_EQ(*d->joints[2].end_site, Vec3(0, 0, 12));

  Result<Skeleton> s = parse_skeleton(kRobot, "robot.toml");
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->num_joints(), 3);
  EXPECT_EQ(s->parent(2), 1);
  EXPECT_EQ(s->up_axis(), Axis::kZ);
}

TEST(SkeletonFile, ShippedChainSkeletonLoads) {
  Result<Skeleton> s = load_skeleton(test::data_path("positions/chain5_skeleton.toml"));
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->name(), "chain5");
  ASSERT_EQ(s->num_joints(), 5);
  EXPECT_EQ(s->joint_name(4), "Tip");
  EXPECT_EQ(s->offset(4), Vec3(0, 0.5, 0));
  EXPECT_TRUE(s->end_site(4).has_value());
}

// The shipped topologies for joint-position input keep their datasets' column order, stand
// as T-poses, and are named from their hierarchies with every body key (no preset needed).
TEST(SkeletonFile, ShippedPositionTopologiesKeepTheirOrderAndNameEveryBodyKey) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> files = {
      {"smpl24",
       {"Pelvis", "L_Hip", "R_Hip", "Spine1", "L_Knee", "R_Knee", "Spine2", "L_Ankle", "R_Ankle", "Spine3", "L_Foot",
        "R_Foot", "Neck", "L_Collar", "R_Collar", "Head", "L_Shoulder", "R_Shoulder", "L_Elbow", "R_Elbow", "L_Wrist",
        "R_Wrist", "L_Hand", "R_Hand"}},
      {"h36m17",
       {"Hip", "RHip", "RKnee", "RFoot", "LHip", "LKnee", "LFoot", "Spine", "Thorax", "Neck", "Head", "LShoulder",
        "LElbow", "LWrist", "RShoulder", "RElbow", "RWrist"}}};
  const Result<std::vector<Rig>> presets = builtin_rigs();
  ASSERT_TRUE(presets.ok()) << presets.status().to_string();
  for (const auto& [name, order] : files) {
    SCOPED_TRACE(name);
    Result<Skeleton> s = load_skeleton(test::source_path("configs/skeletons/" + name + ".toml"));
    ASSERT_TRUE(s.ok()) << s.status().to_string();
    ASSERT_EQ(s->num_joints(), static_cast<int>(order.size()));
    for (JointIndex j = 0; j < s->num_joints(); ++j) EXPECT_EQ(s->joint_name(j), order[static_cast<size_t>(j)]);
    EXPECT_TRUE(rest_pose_stands(*s));
    const std::optional<InferredRig> rig = infer_rig(*s, *presets);
    ASSERT_TRUE(rig.has_value());
    EXPECT_TRUE(rig->from_hierarchy);
    const std::map<std::string, std::string> keys(rig->rig.map.begin(), rig->rig.map.end());
    const bool smpl = name == "smpl24";
    EXPECT_EQ(keys.at("Hips"), smpl ? "Pelvis" : "Hip");
    EXPECT_EQ(keys.at("LeftUpperLeg"), smpl ? "L_Hip" : "LHip");
    EXPECT_EQ(keys.at("RightLowerLeg"), smpl ? "R_Knee" : "RKnee");
    EXPECT_EQ(keys.at("LeftFoot"), smpl ? "L_Ankle" : "LFoot");
    EXPECT_EQ(keys.at("LeftUpperArm"), smpl ? "L_Shoulder" : "LShoulder");
    EXPECT_EQ(keys.at("RightLowerArm"), smpl ? "R_Elbow" : "RElbow");
    EXPECT_EQ(keys.at("LeftHand"), smpl ? "L_Wrist" : "LWrist");
    EXPECT_EQ(keys.at("Head"), "Head");
    EXPECT_EQ(keys.at("Neck"), "Neck");
    if (smpl) {
      EXPECT_EQ(keys.at("LeftShoulder"), "L_Collar");
      EXPECT_EQ(keys.at("LeftToes"), "L_Foot");
      EXPECT_EQ(keys.at("UpperChest"), "Spine3");
    }
  }
}

// Kinect v2's topology keeps the SDK's joint order (NTU RGB+D's columns), which lists Neck
// before its parent: it loads as a positions topology, parents first, and names its body.
TEST(SkeletonFile, TheKinectTopologyLoadsParentsFirstAndNamesEveryBodyKey) {
  const std::string path = test::source_path("configs/skeletons/kinect_v2_25.toml");
  EXPECT_FALSE(load_skeleton(path).ok());  // not a target body as written
  Result<PositionsTopology> t = load_positions_topology(path);
  ASSERT_TRUE(t.ok()) << t.status().to_string();
  ASSERT_EQ(t->skeleton.joints.size(), 25u);
  ASSERT_EQ(t->file_order.size(), 25u);
  std::map<std::string, size_t> place;  // joint -> its line in the file, in joint order
  for (size_t k = 0; k < 25; ++k) place[t->skeleton.joints[k].name] = t->file_order[k];
  EXPECT_EQ(place.at("SpineBase"), 0u);
  EXPECT_EQ(place.at("Neck"), 2u);
  EXPECT_EQ(place.at("SpineShoulder"), 20u);
  EXPECT_EQ(place.at("ThumbRight"), 24u);
  Result<Skeleton> s = build_skeleton(t->skeleton);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(rest_pose_stands(*s));
  const Result<std::vector<Rig>> presets = builtin_rigs();
  ASSERT_TRUE(presets.ok());
  const std::optional<InferredRig> rig = infer_rig(*s, *presets);
  ASSERT_TRUE(rig.has_value());
  const std::map<std::string, std::string> keys(rig->rig.map.begin(), rig->rig.map.end());
  EXPECT_EQ(keys.at("Hips"), "SpineBase");
  EXPECT_EQ(keys.at("Chest"), "SpineShoulder");
  EXPECT_EQ(keys.at("LeftUpperArm"), "ShoulderLeft");
  EXPECT_EQ(keys.at("RightHand"), "WristRight");
  EXPECT_EQ(keys.at("LeftFoot"), "AnkleLeft");
  EXPECT_EQ(keys.at("LeftToes"), "FootLeft");
  EXPECT_EQ(keys.at("Head"), "Head");
  // A listing with a real fault still fails at its line.
  EXPECT_TRUE(failed_at(parse_positions_topology("[[joint]]\nname = \"A\"\nparent = \"B\"\noffset = [0, 1, 0]\n"
                                                 "[[joint]]\nname = \"B\"\nparent = \"A\"\noffset = [0, 1, 0]\n",
                                                 "t.toml")
                            .status(),
                        ErrorCode::kConfig, "t.toml", 1, "no root"));
}

TEST(SkeletonFile, WriteThenReadRoundTripsBitForBit) {
  test::ScratchDir dir;
  // Random offsets exercise the shortest round-trip formatting; names need escaping.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SkeletonDesc desc = test::make_random_skeleton(seed, 12).to_desc();
    desc.name = "we \"quote\" \\ it";
    const std::string old_name = desc.joints[3].name;
    desc.joints[3].name = "odd \"name\"\t";
    for (JointDesc& j : desc.joints)
      if (j.parent == old_name) j.parent = desc.joints[3].name;
    desc.joints[5].end_site = Vec3(0.1, -1.0 / 3.0, 1e-300);
    Result<Skeleton> s = build_skeleton(desc);
    ASSERT_TRUE(s.ok()) << s.status().to_string();
    const std::string path = dir.str("seed" + std::to_string(seed) + ".toml");
    ASSERT_TRUE(write_skeleton_file(path, *s).ok());
    Result<Skeleton> back = load_skeleton(path);
    ASSERT_TRUE(back.ok()) << "seed " << seed << ": " << back.status().to_string();
    EXPECT_EQ(back->name(), s->name());
    EXPECT_EQ(back->up_axis(), s->up_axis());
    ASSERT_EQ(back->num_joints(), s->num_joints());
    for (JointIndex j = 0; j < s->num_joints(); ++j) {
      EXPECT_EQ(back->joint_name(j), s->joint_name(j));
      EXPECT_EQ(back->parent(j), s->parent(j));
      EXPECT_EQ(back->offset(j), s->offset(j)) << "seed " << seed << " joint " << j;  // exact
      EXPECT_EQ(back->end_site(j), s->end_site(j));
    }
  }
}

TEST(SkeletonFile, WriterRejectsXUp) {
  SkeletonDesc d;
  d.up_axis = Axis::kX;
  d.joints = {{"A", "", Vec3::Zero(), {}}};
  Result<Skeleton> s = build_skeleton(d);
  ASSERT_TRUE(s.ok());
  test::ScratchDir dir;
  EXPECT_TRUE(failed_at(write_skeleton_file(dir.str("x.toml"), *s), ErrorCode::kUnsupported, dir.str("x.toml"), 0, "x-up"));
}

TEST(SkeletonFile, RejectsBadFilesAtTheJointsLine) {
  struct Case {
    const char* text;
    int line;
    const char* message;
  };
  const Case cases[] = {
      {"name = \"r\"\n", 0, "no [[joint]] tables"},
      {"joint = 3\n", 1, "joint: expected [[joint]] tables, got integer 3"},
      {"[[joint]]\nparent = \"\"\noffset = [0, 0, 0]\n", 1, "joint: missing key \"name\""},
      {"[[joint]]\nname = \"A\"\n", 1, "joint \"A\": missing key \"offset\""},
      {"[[joint]]\nname = \"\"\noffset = [0, 0, 0]\n", 2, "joint.name: empty joint name"},
      {"[[joint]]\nname = \"A\"\noffset = [0, 0]\n", 3, "joint.offset: expected an array of 3 numbers [x, y, z], got array"},
      {"[[joint]]\nname = \"A\"\noffset = [0, \"a\", 0]\n", 3, "joint.offset: element 1: expected a finite number, got string \"a\""},
      {"[[joint]]\nname = \"A\"\noffset = [0, nan, 0]\n", 3, "element 1: expected a finite number, got float nan"},
      {"[[joint]]\nname = \"A\"\noffset = [0, 0, 0]\nend_site = 1\n", 4, "joint.end_site: expected an array of 3 numbers"},
      {"[[joint]]\nname = \"A\"\noffset = [0, 0, 0]\nofset = [1, 1, 1]\n", 4, "unknown key \"joint.ofset\" (did you mean \"joint.offset\"?)"},
      {"up_axis = \"x\"\n[[joint]]\nname = \"A\"\noffset = [0, 0, 0]\n", 1, "up_axis: expected \"y\" or \"z\", got \"x\""},
      {"[[joint]]\nname = \"A\"\noffset = [0, 0, 0]\n[[joint]]\nname = \"A\"\nparent = \"A\"\noffset = [0, 0, 0]\n", 5,
       "duplicate joint name \"A\" (first on line 1)"},
  };
  for (const Case& c : cases)
    EXPECT_TRUE(failed_at(parse_skeleton_file(c.text, "s.toml").status(), ErrorCode::kConfig, "s.toml", c.line, c.message))
        << c.text;
}

TEST(SkeletonFile, StructureErrorsFromBuildSkeletonGetTheJointsLine) {
  const std::string head = "[[joint]]\nname = \"Hips\"\noffset = [0, 1, 0]\n";  // lines 1-3
  struct Case {
    std::string text;
    int line;
    const char* message;
  };
  const Case cases[] = {
      {head + "[[joint]]\nname = \"Leg\"\nparent = \"Hip\"\noffset = [0, -1, 0]\n", 4, "joint \"Leg\": parent \"Hip\" does not exist"},
      {head + "[[joint]]\nname = \"Arm\"\noffset = [1, 0, 0]\n", 4, "joint \"Arm\": a second root"},
      {head + "[[joint]]\nname = \"Hand\"\nparent = \"Arm\"\noffset = [1, 0, 0]\n[[joint]]\nname = \"Arm\"\nparent = \"Hips\"\noffset = [1, 0, 0]\n",
       4, "joint \"Hand\": parent \"Arm\" is listed after its child"},
  };
  for (const Case& c : cases) {
    const Status s = parse_skeleton(c.text, "s.toml").status();
    EXPECT_TRUE(failed_at(s, ErrorCode::kConfig, "s.toml", c.line, c.message)) << c.text;
  }
}

}  // namespace
}  // namespace motionmill::io
