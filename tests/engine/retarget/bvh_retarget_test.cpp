// Retargeting real clips (tests/data/bvh): identity on every fixture, and the CMU
// jumping-jacks clip onto the cgspeed CMU skeleton and back.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/constraints/contact_detection.h"
#include "engine/math/so3.h"
#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/rig_file.h"
#include "io/config/skeleton_file.h"
#include "tests/engine/retarget/humanoid_fixture.h"
#include "tests/engine/retarget/retarget_helpers.h"

namespace motionmill {
namespace {

Result<io::BvhData> read_fixture(const std::string& path) {
  io::BvhReadOptions options;
  options.ignore_non_root_positions = path.find("nonstd_") != std::string::npos;
  return io::read_bvh(path, options);
}

TEST(BvhRetarget, IdentityOnEveryFixture) {
  const std::vector<std::string> files = test::bvh_fixture_files();
  if (files.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    Result<io::BvhData> bvh = read_fixture(path);
    ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
    const Skeleton& s = bvh->skeleton;
    const Motion clip = slice_motion(bvh->motion, {0, std::min<long long>(200, bvh->motion.num_frames())});
    const std::vector<Vec3> x = test::positions_of(s, clip);
    const double height = std::max(skeleton_size(s), 1e-12);
    RetargetOptions options;
    // Tiny fixtures (2 joints) have no measurable leg: copy the root there.
    if (!(leg_length(s) > 0.0)) options.root.kind = RootMode::Kind::kCopy;
    const test::RetargetRun run = test::run_retarget(s, clip, s, options);
    EXPECT_LE(test::max_distance(run.poses.positions, x), 1e-9 * height);
    EXPECT_EQ(run.motion.has_joint_translations(), clip.has_joint_translations() &&
                                                       std::count(clip.translation_animated.begin(),
                                                                  clip.translation_animated.end(), 1) > 0);
  }
}

// The two CMU skeletons share one structure (31 joints, same parents, other names, other
// proportions, arms down vs arms out at rest). The rigs pair them joint by joint through
// canonical keys (own keys where the canonical set has none).
std::pair<Rig, Rig> cmu_rigs(const Skeleton& ad, const Skeleton& cg) {
  const std::vector<std::pair<std::string, std::string>> canonical = {
      {"LeftUpLeg", "LeftUpperLeg"},   {"LeftLeg", "LeftLowerLeg"},   {"LeftFoot", "LeftFoot"},
      {"LeftToeBase", "LeftToes"},     {"RightUpLeg", "RightUpperLeg"}, {"RightLeg", "RightLowerLeg"},
      {"RightFoot", "RightFoot"},      {"RightToeBase", "RightToes"}, {"LowerBack", "Spine"},
      {"Spine", "Chest"},              {"Spine1", "UpperChest"},      {"Neck1", "UpperNeck"},
      {"LeftShoulder", "LeftShoulder"}, {"LeftArm", "LeftUpperArm"},  {"LeftForeArm", "LeftLowerArm"},
      {"RightShoulder", "RightShoulder"}, {"RightArm", "RightUpperArm"}, {"RightForeArm", "RightLowerArm"}};
  Rig a, c;
  a.name = "cmu_animated_drawings";
  c.name = "cmu_cgspeed";
  for (JointIndex j = 0; j < cg.num_joints(); ++j) {
    std::string key = cg.joint_name(j);
    const auto it = std::find_if(canonical.begin(), canonical.end(),
                                 [&key](const auto& entry) { return entry.first == key; });
    if (it != canonical.end()) key = it->second;
    a.map.emplace_back(key, ad.joint_name(j));
    c.map.emplace_back(key, cg.joint_name(j));
  }
  return {a, c};
}

TEST(BvhRetarget, CmuJumpingJacksOntoCgspeedSkeletonAndBack) {
  const std::string dir = test::bvh_fixture_dir();
  if (dir.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  Result<io::BvhData> jacks = read_fixture(dir + "/cmu_14_14_jumpingjacks_30fps_adcmu.bvh");
  Result<io::BvhData> walk = read_fixture(dir + "/cmu_12_01_walk_cgspeed.bvh");
  ASSERT_TRUE(jacks.ok()) << jacks.status().to_string();
  ASSERT_TRUE(walk.ok()) << walk.status().to_string();
  const Skeleton& ad = jacks->skeleton;
  const Skeleton& cg = walk->skeleton;
  ASSERT_EQ(ad.num_joints(), cg.num_joints());
  for (JointIndex j = 0; j < ad.num_joints(); ++j) ASSERT_EQ(ad.parent(j), cg.parent(j)) << j;
  const auto [ad_rig, cg_rig] = cmu_rigs(ad, cg);
  const Motion& clip = jacks->motion;

  const test::RetargetRun there = test::run_retarget(ad, clip, cg, {}, &ad_rig, &cg_rig);
  EXPECT_EQ(there.plan.mapping.num_mapped(), 31);
  EXPECT_GT(there.plan.leg_ratio, 0.8);
  EXPECT_LT(there.plan.leg_ratio, 1.25);
  EXPECT_LE(there.metrics.max_bone_length_error, 1e-12);
  EXPECT_LE(there.metrics.max_direction_error_deg, 1e-6);
  EXPECT_NEAR(there.metrics.root_height_ratio, there.plan.leg_ratio, 1e-9);
  // The arms-down rest of one rig and the arms-out rest of the other are aligned.
  const JointIndex arm = *cg.find("LeftArm");
  EXPECT_GT(angle_between(there.plan.retarget_pose_global[static_cast<size_t>(arm)], Quat::Identity()), 1.0);

  // Back, on the same floor (the ground of the original clip, moved into the back trip's
  // target world should the guessed up axes differ).
  const Quat back_world = rotation_between(Vec3::Unit(axis_index(cg.up_axis())), Vec3::Unit(axis_index(ad.up_axis())));
  const double there_floor = make_root_map(there.plan, there.ground).target_floor;
  const ClipGround back_ground{(back_world * (there_floor * Vec3::Unit(axis_index(cg.up_axis()))))[axis_index(ad.up_axis())]};
  const test::RetargetRun back = test::run_retarget(cg, there.motion, ad, {}, &cg_rig, &ad_rig, &back_ground);
  const std::vector<Vec3> x = test::positions_of(ad, clip);
  const double height = skeleton_height(ad);
  EXPECT_LE(test::max_distance(back.poses.positions, x), 1e-3 * height);
  RecordProperty("round_trip_error_over_height", std::to_string(test::max_distance(back.poses.positions, x) / height));
}

// The same pairing through the shipped rig presets (configs/rigs), when they exist.
TEST(BvhRetarget, CmuJumpingJacksThroughRigPresets) {
  const std::string dir = test::bvh_fixture_dir();
  const std::string ad_path = test::source_path("configs/rigs/cmu_adcmu.toml");
  const std::string cg_path = test::source_path("configs/rigs/cmu.toml");
  if (dir.empty() || !std::filesystem::exists(ad_path) || !std::filesystem::exists(cg_path))
    GTEST_SKIP() << "no BVH fixtures or rig presets";
  Result<io::BvhData> jacks = read_fixture(dir + "/cmu_14_14_jumpingjacks_30fps_adcmu.bvh");
  Result<io::BvhData> walk = read_fixture(dir + "/cmu_12_01_walk_cgspeed.bvh");
  Result<Rig> ad_rig = io::load_rig(ad_path);
  Result<Rig> cg_rig = io::load_rig(cg_path);
  ASSERT_TRUE(jacks.ok() && walk.ok());
  ASSERT_TRUE(ad_rig.ok()) << ad_rig.status().to_string();
  ASSERT_TRUE(cg_rig.ok()) << cg_rig.status().to_string();
  const Skeleton& ad = jacks->skeleton;
  const Skeleton& cg = walk->skeleton;
  RetargetOptions copy;
  copy.root.kind = RootMode::Kind::kCopy;  // the round trip then needs no shared floor
  const test::RetargetRun there = test::run_retarget(ad, jacks->motion, cg, copy, &*ad_rig, &*cg_rig);
  const test::RetargetRun back = test::run_retarget(cg, there.motion, ad, copy, &*cg_rig, &*ad_rig);
  EXPECT_LE(there.metrics.max_bone_length_error, 1e-12);
  const std::vector<Vec3> x = test::positions_of(ad, jacks->motion);
  const double height = skeleton_height(ad);
  const JointMapping& m = back.plan.mapping;
  int checked = 0;
  for (JointIndex j = 0; j < ad.num_joints(); ++j) {
    // Body joints mapped both ways whose whole chain is mapped too (an unmapped joint
    // above keeps its rest rotation, so what hangs below it cannot come back).
    bool chain_mapped = true;
    for (JointIndex a : ad.chain_to(j)) chain_mapped = chain_mapped && m.is_mapped(a);
    if (!chain_mapped) continue;
    ++checked;
    for (long long f = 0; f < jacks->motion.num_frames(); ++f)
      ASSERT_LE((back.poses.position(f, j) - x[static_cast<size_t>(f * ad.num_joints() + j)]).norm(), 1e-3 * height)
          << "frame " << f << " joint " << ad.joint_name(j);
  }
  EXPECT_GE(checked, 15);
}

// Over the frames of a retarget, the largest distance between the target's lowest point
// (a foot) above the floor and the reference's, scaled by the leg ratio.
double feet_off_the_scaled_reference(const test::RetargetRun& run) {
  const int up = axis_index(run.plan.target->up_axis());
  const auto lowest = [up](const Poses& p, long long f) {
    double low = INFINITY;
    for (JointIndex j = 0; j < p.num_joints; ++j) low = std::min(low, p.position(f, j)[up]);
    return low;
  };
  const double floor = run.ground.reference_floor;
  double worst = 0;
  for (long long f = 0; f < run.motion.num_frames(); ++f) {
    const double ref_feet = lowest(run.reference_poses, f) - floor, tgt_feet = lowest(run.poses, f) - floor;
    worst = std::max(worst, std::abs(tgt_feet - run.plan.leg_ratio * ref_feet));
  }
  return worst;
}

// The CMU walk with its rig preset, and a layout skeleton file (tests/data/skeletons) with
// its own; `ok` false (and a failure recorded) when any does not load.
struct WalkAndLayout {
  bool ok = false;
  Skeleton layout;
  Rig cmu_rig, layout_rig;
  io::BvhData walk;
};
WalkAndLayout load_walk_and_layout(const std::string& dir, const std::string& preset, const std::string& layout) {
  WalkAndLayout out;
  Result<io::BvhData> walk = read_fixture(dir + "/cmu_12_01_walk_cgspeed.bvh");
  Result<Rig> cmu_rig = io::load_rig(test::source_path("configs/rigs/cmu.toml"));
  Result<Rig> layout_rig = io::load_rig(test::source_path("configs/rigs/" + preset + ".toml"));
  Result<Skeleton> skeleton = io::load_skeleton(test::data_path("skeletons/" + layout + ".toml"));
  for (const Status& st : {walk.status(), cmu_rig.status(), layout_rig.status(), skeleton.status()}) {
    EXPECT_TRUE(st.ok()) << st.to_string();
    if (!st.ok()) return out;
  }
  out.walk = std::move(walk).value();
  out.cmu_rig = std::move(cmu_rig).value();
  out.layout_rig = std::move(layout_rig).value();
  out.layout = std::move(skeleton).value();
  out.ok = true;
  return out;
}

// A standing T-pose target with prefixed names (Mixamo's layout, tests/data/skeletons,
// through the mixamo rig preset): every body joint pairs with the CMU walk's, the ratio is
// the pelvis heights', and the feet stay where the reference's are, scaled.
TEST(BvhRetarget, CmuWalkOntoAMixamoLayoutThroughItsPreset) {
  const std::string dir = test::bvh_fixture_dir();
  if (dir.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  const WalkAndLayout in = load_walk_and_layout(dir, "mixamo", "mixamo_layout");
  ASSERT_TRUE(in.ok);
  const Skeleton& mixamo = in.layout;
  const io::BvhData& walk = in.walk;
  ASSERT_TRUE(rest_pose_stands(mixamo));
  const test::RetargetRun there =
      test::run_retarget(walk.skeleton, walk.motion, mixamo, {}, &in.cmu_rig, &in.layout_rig);
  // 22 body joints: the keys both presets have (CMU's fingers are rig-own keys).
  EXPECT_EQ(there.plan.mapping.num_mapped(), 22);
  EXPECT_NEAR(there.plan.leg_ratio, leg_length(mixamo) / leg_length(walk.skeleton), 1e-12);
  EXPECT_LE(there.metrics.max_bone_length_error, 1e-12);
  // Within 15% of the leg: the layout's ankle sits higher above its toes than CMU's (8% of
  // the leg against about 3%), which directions and a scaled root carry over as they are;
  // plants and floor constraints are what put such feet down.
  EXPECT_LE(feet_off_the_scaled_reference(there), 0.15 * leg_length(mixamo));
  // And the body stands on the floor: the per-frame lowest point's 2nd percentile (the floor
  // estimate's own statistic) within 2% of the leg above the mapped floor. CMU's rest legs
  // splay by ~20 degrees; measured by its pelvis height alone the ratio came out 6.54
  // instead of 6.05, and the Mixamo body walked 8 cm (8% of its leg) above the floor.
  std::vector<double> lowest(static_cast<size_t>(there.motion.num_frames()), INFINITY);
  const int up = axis_index(mixamo.up_axis());
  for (long long f = 0; f < there.motion.num_frames(); ++f)
    for (JointIndex j = 0; j < mixamo.num_joints(); ++j)
      lowest[static_cast<size_t>(f)] = std::min(lowest[static_cast<size_t>(f)], there.poses.position(f, j)[up]);
  std::sort(lowest.begin(), lowest.end());
  const double floor = make_root_map(there.plan, there.ground).target_floor;
  EXPECT_LE(std::abs(lowest[lowest.size() / 50] - floor), 0.02 * leg_length(mixamo));
}

// A reference whose hips sit exactly left and right of its pelvis (SST's rig) onto the CMU
// body (hips down-forward, zero-length LowerBack): the pelvis's rest alignment has one
// determined direction. It used to turn the CMU pelvis by ~90 degrees (one thigh bone 131
// degrees off its reference, the other 42); now both hips are about equally off (their
// offsets do differ), the pelvis stays near its rest, and the worst bone is the hips'.
TEST(BvhRetarget, OppositeHipsOfTheReferenceDoNotTurnTheTargetPelvis) {
  const std::string dir = test::bvh_fixture_dir();
  if (dir.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  Result<io::BvhData> sst = read_fixture(dir + "/sst20_walk_circle_padded_names.bvh");
  Result<io::BvhData> walk = read_fixture(dir + "/cmu_12_01_walk_cgspeed.bvh");
  Result<Rig> sst_rig = io::load_rig(test::source_path("configs/rigs/sst20.toml"));
  Result<Rig> cmu_rig = io::load_rig(test::source_path("configs/rigs/cmu.toml"));
  ASSERT_TRUE(sst.ok() && walk.ok() && sst_rig.ok() && cmu_rig.ok());
  const test::RetargetRun run = test::run_retarget(sst->skeleton, sst->motion, walk->skeleton, {}, &*sst_rig, &*cmu_rig);
  const Skeleton& cmu = walk->skeleton;
  const JointIndex hips = *cmu.find("Hips");
  EXPECT_LE(angle_between(run.plan.retarget_pose_global[static_cast<size_t>(hips)], Quat::Identity()), 0.05);
  EXPECT_LE(run.metrics.max_direction_error_deg, 50.0);
  // Each thigh bone (hips to knee chain start) against its reference, in the rest pose.
  const std::vector<Vec3> rest = cmu.rest_positions();
  std::vector<double> off;
  for (const char* side : {"LeftUpLeg", "RightUpLeg"}) {
    const JointIndex k = *cmu.find(side);
    const Vec3 bone = run.plan.retarget_pose_global[static_cast<size_t>(hips)] *
                      (rest[static_cast<size_t>(k)] - rest[static_cast<size_t>(hips)]);
    const JointIndex rk = run.plan.mapping.reference_of_target[static_cast<size_t>(k)];
    const JointIndex rh = run.plan.mapping.reference_of_target[static_cast<size_t>(hips)];
    const std::vector<Vec3> ref_rest = sst->skeleton.rest_positions();
    const Vec3 ref_bone = ref_rest[static_cast<size_t>(rk)] - ref_rest[static_cast<size_t>(rh)];
    off.push_back(std::acos(std::clamp(bone.normalized().dot(ref_bone.normalized()), -1.0, 1.0)));
  }
  EXPECT_NEAR(off[0], off[1], 0.2) << off[0] << " vs " << off[1];  // 41 and 48 degrees (were 42 and 131)
}

// Two more standing T-pose layouts through their presets: the Unreal mannequin (Z up, a
// static root above the pelvis, twist and ik bones that nothing drives) and Xsens MVN
// (four chest joints, Hip/Knee/Ankle names). Every body joint pairs with the walk's, bones
// stay rigid, and the feet stay where the reference's are, scaled.
TEST(BvhRetarget, CmuWalkOntoUnrealAndXsensLayoutsThroughTheirPresets) {
  const std::string dir = test::bvh_fixture_dir();
  if (dir.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  for (const char* preset : {"ue_mannequin", "xsens_mvn"}) {
    SCOPED_TRACE(preset);
    const WalkAndLayout in = load_walk_and_layout(dir, preset, std::string(preset) + "_layout");
    ASSERT_TRUE(in.ok);
    const Skeleton& body = in.layout;
    ASSERT_TRUE(rest_pose_stands(body));
    const test::RetargetRun there =
        test::run_retarget(in.walk.skeleton, in.walk.motion, body, {}, &in.cmu_rig, &in.layout_rig);
    // Hips, Spine, Chest, UpperChest, Neck, Head and 8 joints per side (clavicle to hand,
    // upper leg to toes): the keys both presets have.
    EXPECT_EQ(there.plan.mapping.num_mapped(), 22);
    EXPECT_NEAR(there.plan.leg_ratio, leg_length(body) / leg_length(in.walk.skeleton), 1e-12);
    EXPECT_LE(there.metrics.max_bone_length_error, 1e-12);
    // The pelvis (the Unreal layout's below its static root and beside the ik_* bones)
    // rides at the reference's height times the leg ratio.
    EXPECT_NEAR(there.metrics.root_height_ratio, there.plan.leg_ratio, 1e-9 * there.plan.leg_ratio);
    EXPECT_LE(there.metrics.mean_direction_error_deg, 10.0);
    // The walk's Neck1 has no counterpart: the target's neck bone follows the reference's
    // Neck -> Neck1 -> Head chain in every frame (it followed Neck alone: 10-14 degrees off).
    const auto joint_of = [&](const std::string& key) {
      for (const auto& [k, joint] : in.layout_rig.map)
        if (k == key) return *body.find(joint);
      return kNoParent;
    };
    const JointIndex neck = joint_of("Neck"), head = joint_of("Head");
    ASSERT_NE(neck, kNoParent);
    ASSERT_EQ(there.plan.swing_child[static_cast<size_t>(neck)], head);
    const JointIndex ref_neck = there.plan.mapping.reference_of_target[static_cast<size_t>(neck)];
    const JointIndex ref_head = there.plan.mapping.reference_of_target[static_cast<size_t>(head)];
    for (long long f = 0; f < there.motion.num_frames(); ++f) {
      const Vec3 bone = there.poses.position(f, head) - there.poses.position(f, neck);
      const Vec3 chain = there.plan.world_from_reference *
                         (there.reference_poses.position(f, ref_head) - there.reference_poses.position(f, ref_neck));
      ASSERT_LE(std::atan2(bone.cross(chain).norm(), bone.dot(chain)), 1e-9) << "frame " << f;
    }
    // Each toe's rise above its lowest point over the walk is the reference toe's, scaled
    // (each measured along its own body's up axis: the walk is Y-up, the mannequin Z-up).
    for (const char* key : {"LeftToes", "RightToes"}) {
      const JointIndex t = joint_of(key);
      const JointIndex r = there.plan.mapping.reference_of_target[static_cast<size_t>(t)];
      ASSERT_NE(r, kNoParent) << key;
      const int tu = axis_index(body.up_axis()), ru = axis_index(in.walk.skeleton.up_axis());
      const long long frames = there.motion.num_frames();
      double tmin = INFINITY, rmin = INFINITY;
      for (long long f = 0; f < frames; ++f) {
        tmin = std::min(tmin, there.poses.position(f, t)[tu]);
        rmin = std::min(rmin, there.reference_poses.position(f, r)[ru]);
      }
      double worst = 0;
      for (long long f = 0; f < frames; ++f)
        worst = std::max(worst, std::abs((there.poses.position(f, t)[tu] - tmin) -
                                         there.plan.leg_ratio * (there.reference_poses.position(f, r)[ru] - rmin)));
      EXPECT_LE(worst, 0.15 * leg_length(body)) << key;
    }
  }
}

// A target whose rest pose lies along +X (LAFAN1's layout, tests/data/skeletons, through
// the lafan1 rig preset): its pelvis is 2 cm above its lowest rest point, so measuring the
// leg by that height scaled the root by 0.27 instead of ~5.7 and walked the feet 84 cm
// under the floor. The walk carried onto it keeps its feet where the reference's are
// (scaled), and the ratio back is the inverse (each body is measured on its own).
TEST(BvhRetarget, CmuWalkOntoARestPoseAlongXKeepsItsFeetOnTheFloor) {
  const std::string dir = test::bvh_fixture_dir();
  if (dir.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  const WalkAndLayout in = load_walk_and_layout(dir, "lafan1", "lafan1_layout");
  ASSERT_TRUE(in.ok);
  const Skeleton& lafan = in.layout;
  const io::BvhData& walk = in.walk;
  const Skeleton& cmu = walk.skeleton;
  ASSERT_TRUE(rest_pose_stands(cmu));
  ASSERT_FALSE(rest_pose_stands(lafan));

  const test::RetargetRun there = test::run_retarget(cmu, walk.motion, lafan, {}, &in.cmu_rig, &in.layout_rig);
  EXPECT_EQ(there.plan.mapping.num_mapped(), 22);
  EXPECT_NEAR(there.plan.leg_ratio, leg_chain_length(lafan) / leg_chain_length(cmu), 1e-12);
  EXPECT_LE(there.metrics.max_bone_length_error, 1e-12);
  const double leg = leg_chain_length(lafan), off = feet_off_the_scaled_reference(there);
  EXPECT_LE(off, 0.05 * leg);
  RecordProperty("feet_off_the_scaled_reference_over_leg", std::to_string(off / leg));

  const test::RetargetRun back = test::run_retarget(lafan, there.motion, cmu, {}, &in.layout_rig, &in.cmu_rig);
  EXPECT_NEAR(there.plan.leg_ratio * back.plan.leg_ratio, 1.0, 1e-12);

  // Contact detection on the carried walk finds the walk's plants: its thresholds scale
  // with the posed body (the lying rest pose is 5 cm tall along up), and the feet are found
  // down the legs (the lying rest pose has no ground to look for them on).
  const auto plants = [](const Skeleton& s, const Poses& poses, double fps) {
    std::vector<JointIndex> identity(static_cast<size_t>(s.num_joints()));
    for (JointIndex j = 0; j < s.num_joints(); ++j) identity[static_cast<size_t>(j)] = j;
    const std::vector<JointIndex> feet = guess_foot_joints(s);
    std::vector<Constraint> out;
    for (const Constraint& c : detect_contacts(s, poses, fps, identity, s, feet, {}))
      if (c.type == ConstraintType::kPlant) out.push_back(c);
    return out;
  };
  std::vector<std::string> feet;
  for (const JointIndex j : guess_foot_joints(lafan)) feet.push_back(lafan.joint_name(j));
  EXPECT_EQ(feet, (std::vector<std::string>{"LeftFoot", "LeftToe", "RightFoot", "RightToe"}));
  const std::vector<Constraint> on_cmu = plants(cmu, there.reference_poses, walk.motion.fps);
  const std::vector<Constraint> on_lafan = plants(lafan, there.poses, walk.motion.fps);
  ASSERT_GE(on_cmu.size(), 8u);
  EXPECT_EQ(on_lafan.size(), on_cmu.size());
  for (size_t i = 0; i < std::min(on_cmu.size(), on_lafan.size()); ++i) {  // the same steps, give or take frames
    EXPECT_LE(std::max(on_cmu[i].first, on_lafan[i].first), std::min(on_cmu[i].last, on_lafan[i].last)) << i;
  }
}

}  // namespace
}  // namespace motionmill
