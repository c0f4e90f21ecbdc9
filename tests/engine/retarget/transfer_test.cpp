// Plan + transfer + metrics on synthetic humanoids: identity, the seed's scaled target,
// rest alignment, root modes, up-axis change, ground estimate, sharding, bad input.

#include "engine/retarget/transfer.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "engine/retarget/target_scale.h"
#include "tests/engine/retarget/humanoid_fixture.h"
#include "tests/engine/retarget/retarget_helpers.h"

namespace motionmill {
namespace {

using test::make_humanoid;
using test::make_humanoid_motion;
using test::max_distance;
using test::positions_of;
using test::run_retarget;

RetargetOptions with_root(RootMode::Kind kind, RestAlignment align = RestAlignment::kBoneDirection) {
  RetargetOptions o;
  o.root.kind = kind;
  o.rest_alignment = align;
  return o;
}

TEST(Transfer, IdentityReproducesTheClip) {
  for (const bool static_root : {false, true}) {
    const Skeleton body = make_humanoid(static_root);
    const double height = skeleton_height(body);
    const Motion clip = make_humanoid_motion(body, 7, 50);
    const std::vector<Vec3> x = positions_of(body, clip);
    for (const auto kind : {RootMode::Kind::kLegRatio, RootMode::Kind::kCopy}) {
      for (const auto align : {RestAlignment::kBoneDirection, RestAlignment::kNone}) {
        SCOPED_TRACE(std::string(static_root ? "static root" : "moving root") + ", mode " +
                     std::to_string(int(kind)) + ", align " + std::to_string(int(align)));
        const test::RetargetRun run = run_retarget(body, clip, body, with_root(kind, align));
        EXPECT_DOUBLE_EQ(run.plan.leg_ratio, 1.0);
        EXPECT_LE(max_distance(run.poses.positions, x), 1e-9 * height);
        EXPECT_EQ(run.motion.has_joint_translations(), static_root);
        if (static_root) {
          EXPECT_EQ(run.plan.target_translated[1], 1);
          EXPECT_EQ(run.motion.translation_animated[1], 1);
        }
        EXPECT_LE(run.metrics.max_bone_length_error, 1e-12);
        EXPECT_LE(run.metrics.max_direction_error_deg, 1e-6);
        EXPECT_NEAR(run.metrics.root_height_ratio, 1.0, 1e-9);
      }
    }
  }
}

TEST(Transfer, FirstFrameNeutralStillReproducesTheClip) {
  const Skeleton body = make_humanoid();
  const Motion clip = make_humanoid_motion(body, 5, 20);
  RetargetOptions options;
  options.reference_neutral_first_frame = true;
  const test::RetargetRun run = run_retarget(body, clip, body, options);
  EXPECT_LE(max_distance(run.poses.positions, positions_of(body, clip)), 1e-9 * skeleton_height(body));
  // The plan's neutral is frame 0.
  const Poses ref = compute_poses(body, clip);
  EXPECT_TRUE(test::quat_near(run.plan.reference_neutral_global[3], ref.global_rotation(0, 3), 1e-12));
}

// The seed's case: same structure, other lengths. Bone lengths are the target's at every
// frame and every mapped bone points exactly like the reference's.
TEST(Transfer, ScaledTargetKeepsLengthsAndDirections) {
  const Skeleton ref = make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"arms", 1.4}, {"legs", 0.8}};
  Result<Skeleton> scaled = scale_skeleton(ref, nullptr, spec);
  ASSERT_TRUE(scaled.ok()) << scaled.status().to_string();
  const Skeleton& target = *scaled;
  const Motion clip = make_humanoid_motion(ref, 21, 60);
  for (const auto align : {RestAlignment::kNone, RestAlignment::kBoneDirection}) {
    SCOPED_TRACE("align " + std::to_string(int(align)));
    const test::RetargetRun run = run_retarget(ref, clip, target, with_root(RootMode::Kind::kLegRatio, align));
    for (long long f = 0; f < clip.num_frames(); ++f) {
      for (JointIndex k = 1; k < target.num_joints(); ++k) {
        const JointIndex p = target.parent(k);
        const Vec3 t_bone = run.poses.position(f, k) - run.poses.position(f, p);
        const Vec3 r_bone = run.reference_poses.position(f, k) - run.reference_poses.position(f, p);
        EXPECT_NEAR(t_bone.norm(), target.offset(k).norm(), 1e-12);
        const double deg = std::atan2(t_bone.cross(r_bone).norm(), t_bone.dot(r_bone)) * 180.0 / M_PI;
        EXPECT_LE(deg, 1e-6) << "frame " << f << " joint " << target.joint_name(k);
      }
    }
    EXPECT_LE(run.metrics.max_bone_length_error, 1e-12);
    EXPECT_LE(run.metrics.max_direction_error_deg, 1e-6);
    EXPECT_EQ(run.metrics.max_direction_error_deg_per_frame.size(), 60u);
    // The pelvis is the translated root: its height above the floor scales by the leg ratio.
    // Leg lengths: pelvis heights plus the thigh's and shin's slant (0.01 off vertical each).
    const double slant = std::hypot(0.42, 0.01) - 0.42 + std::hypot(0.40, 0.01) - 0.40;
    EXPECT_NEAR(run.plan.leg_ratio, (0.93 - 0.2 * 0.82 + 0.8 * slant) / (0.93 + slant), 1e-12);
    EXPECT_NEAR(run.metrics.root_height_ratio, run.plan.leg_ratio, 1e-9);
  }
}

// Arms rotated 45 degrees down in the target's rest offsets (an A-pose): rest alignment
// brings them back, "none" (copying local rotations) does not.
TEST(Transfer, RestAlignmentHandlesAPoseTarget) {
  const Skeleton ref = make_humanoid();
  SkeletonDesc desc = ref.to_desc();
  desc.name = "apose";
  for (const char* side : {"Left", "Right"}) {
    const JointIndex upper = *ref.find(std::string(side) + "UpperArm");
    const double sign = std::string(side) == "Left" ? -1.0 : 1.0;
    const Quat down(Eigen::AngleAxisd(sign * M_PI / 4, Vec3::UnitZ()));
    for (JointIndex j = upper + 1; j < ref.num_joints(); ++j) {
      if (!ref.is_ancestor_or_self(upper, j)) continue;
      JointDesc& jd = desc.joints[static_cast<size_t>(j)];
      jd.offset = down * jd.offset;
      if (jd.end_site) jd.end_site = down * *jd.end_site;
    }
  }
  const Skeleton apose = test::build_or_die(desc);
  const Motion clip = make_humanoid_motion(ref, 33, 40);
  const std::vector<Vec3> x = positions_of(ref, clip);
  const double height = skeleton_height(ref);

  const test::RetargetRun aligned = run_retarget(ref, clip, apose);
  EXPECT_LE(max_distance(aligned.poses.positions, x), 1e-6 * height);
  const JointIndex upper = *apose.find("LeftUpperArm");
  EXPECT_TRUE(test::quat_near(aligned.plan.retarget_pose_global[static_cast<size_t>(upper)],
                              Quat(Eigen::AngleAxisd(M_PI / 4, Vec3::UnitZ())), 1e-12));
  EXPECT_LE(aligned.metrics.max_direction_error_deg, 1e-6);

  const test::RetargetRun copied = run_retarget(ref, clip, apose, with_root(RootMode::Kind::kLegRatio, RestAlignment::kNone));
  EXPECT_GT(max_distance(copied.poses.positions, x), 0.05 * height);
  EXPECT_GT(copied.metrics.max_direction_error_deg, 40.0);
}

// A reference with a joint the target lacks (CMU's Neck1: "UpperNeck" halves the humanoid's
// Neck -> Head bone): its rotation must still move the target's head. The target's Neck
// swings so that Neck -> Head points along the reference chain (which bends, so the rigid
// target bone is longer than the chord); the head keeps the reference head's rotation and
// every other joint lands on its reference joint. Both transfer paths (moving root: lanes;
// static root: per frame).
TEST(Transfer, AReferenceJointTheTargetLacksStillTurnsTheTargetBone) {
  for (const bool static_root : {false, true}) {
    SCOPED_TRACE(static_root ? "static root" : "moving root");
    const Skeleton target = make_humanoid(static_root);
    SkeletonDesc desc = target.to_desc();
    desc.name = "humanoid_with_upper_neck";
    const auto head = static_cast<size_t>(*target.find("Head"));
    desc.joints[head].parent = "UpperNeck";
    desc.joints[head].offset *= 0.5;
    desc.joints.insert(desc.joints.begin() + static_cast<long>(head), JointDesc{"UpperNeck", "Neck", desc.joints[head].offset, std::nullopt});
    const Skeleton ref = test::build_or_die(desc);
    const Motion clip = make_humanoid_motion(ref, 41, 29);  // UpperNeck turns up to ~100 degrees
    const test::RetargetRun run = run_retarget(ref, clip, target);
    const JointIndex neck = *target.find("Neck");
    EXPECT_EQ(run.plan.swing_child[static_cast<size_t>(neck)], *target.find("Head"));
    EXPECT_EQ(std::count_if(run.plan.swing_child.begin(), run.plan.swing_child.end(),
                            [](JointIndex d) { return d != kNoParent; }),
              1);
    const JointIndex target_head = *target.find("Head"), ref_head = *ref.find("Head"), ref_neck = *ref.find("Neck");
    for (long long f = 0; f < clip.num_frames(); ++f) {
      for (JointIndex k = 0; k < target.num_joints(); ++k) {
        if (k == target_head) continue;
        ASSERT_LE((run.poses.position(f, k) - run.reference_poses.position(f, *ref.find(target.joint_name(k)))).norm(),
                  1e-9)
            << "frame " << f << " joint " << target.joint_name(k);
      }
      const Vec3 t_bone = run.poses.position(f, target_head) - run.poses.position(f, neck);
      const Vec3 r_chain = run.reference_poses.position(f, ref_head) - run.reference_poses.position(f, ref_neck);
      EXPECT_LE(std::atan2(t_bone.cross(r_chain).norm(), t_bone.dot(r_chain)), 1e-9) << "frame " << f;
      EXPECT_TRUE(test::quat_near(run.poses.global_rotation(f, target_head),
                                  run.reference_poses.global_rotation(f, ref_head), 1e-9));
    }
    EXPECT_LE(run.metrics.max_direction_error_deg, 1e-6);
    EXPECT_LE(run.metrics.max_bone_length_error, 1e-12);
  }
}

// The reference moves on a joint above its pelvis (3ds Max Biped: "Bip01" above "Bip01
// Pelvis"; here "Mover" above Hips), and the target's root is a static joint the mapping
// leaves out (Unreal's "root"): the target's Hips, its topmost mapped joint, must carry the
// body's place (it stayed at its rest offset: the body ran on the spot).
TEST(Transfer, TheTopmostMappedJointCarriesTheBodyBelowAnUnmappedRoot) {
  SkeletonDesc desc = test::humanoid_desc();
  desc.name = "humanoid_with_mover";
  desc.joints[0].parent = "Mover";
  desc.joints.insert(desc.joints.begin(), JointDesc{"Mover", "", desc.joints[0].offset, std::nullopt});
  desc.joints[1].offset = Vec3::Zero();
  const Skeleton ref = test::build_or_die(desc);
  const Skeleton target = make_humanoid(/*static_root=*/true);
  const Motion clip = make_humanoid_motion(ref, 8, 25);
  const test::RetargetRun run = run_retarget(ref, clip, target);
  ASSERT_DOUBLE_EQ(run.plan.leg_ratio, 1.0);
  EXPECT_EQ(run.plan.target_translated[static_cast<size_t>(*target.find("Hips"))], 1);
  for (long long f = 0; f < clip.num_frames(); ++f)
    for (JointIndex k = 1; k < target.num_joints(); ++k)
      ASSERT_LE((run.poses.position(f, k) - run.reference_poses.position(f, *ref.find(target.joint_name(k)))).norm(),
                1e-9)
          << "frame " << f << " joint " << target.joint_name(k);
  EXPECT_NEAR(run.metrics.root_height_ratio, 1.0, 1e-9);
}

TEST(Transfer, CopyRootKeepsTranslationExactly) {
  const Skeleton ref = make_humanoid();
  ScaleSpec spec;
  spec.default_factor = 0.5;
  const Skeleton target = *scale_skeleton(ref, nullptr, spec);
  const Motion clip = make_humanoid_motion(ref, 2, 30);
  const test::RetargetRun run = run_retarget(ref, clip, target, with_root(RootMode::Kind::kCopy));
  for (long long f = 0; f < clip.num_frames(); ++f)
    EXPECT_EQ(run.motion.root_translations[static_cast<size_t>(f)], clip.root_translations[static_cast<size_t>(f)]);
}

TEST(Transfer, LegRatioScalesHeightAndDisplacement) {
  const Skeleton ref = make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"legs", 0.5}};
  const Skeleton target = *scale_skeleton(ref, nullptr, spec);
  // Legs 0.82 -> 0.41 long: leg length 0.93 -> 0.52, plus the thigh's and shin's slant.
  const double slant = std::hypot(0.42, 0.01) - 0.42 + std::hypot(0.40, 0.01) - 0.40;
  const double ratio = (0.52 + 0.5 * slant) / (0.93 + slant);
  Motion clip = make_rest_motion(ref, 3, 30.0);
  clip.root_translations = {Vec3(1.0, 0.93, 2.0), Vec3(1.5, 1.13, 2.0), Vec3(0.0, 0.73, 4.0)};
  ClipGround ground;
  ground.reference_floor = 0.1;
  const test::RetargetRun run =
      run_retarget(ref, clip, target, with_root(RootMode::Kind::kLegRatio), nullptr, nullptr, &ground);
  EXPECT_NEAR(run.plan.leg_ratio, ratio, 1e-12);
  // Thigh and shin are what the legs group halves (the hip offset and the toes keep theirs).
  EXPECT_NEAR(run.plan.stride_ratio, 0.5, 1e-12);
  // About the world origin, the floor included: heights above the floor (0.83, 1.03, 0.63)
  // scale by the leg ratio, so the target stands on the floor mapped; travel along the
  // ground by the stride ratio.
  for (size_t f = 0; f < 3; ++f) {
    const Vec3& x = clip.root_translations[f];
    EXPECT_LE((run.motion.root_translations[f] - Vec3(0.5 * x.x(), ratio * x.y(), 0.5 * x.z())).norm(), 1e-12) << f;
  }
  const RootMap map = make_root_map(run.plan, ground);
  EXPECT_NEAR(map.target_floor, 0.1 * ratio, 1e-15);
  for (size_t f = 0; f < 3; ++f)
    EXPECT_NEAR(run.motion.root_translations[f].y() - map.target_floor,
                ratio * (clip.root_translations[f].y() - ground.reference_floor), 1e-12);

  // Estimated ground on the rest pose: the toe tips at root height - 0.93.
  const ClipGround estimated = estimate_ground(run.plan, clip, run.reference_poses);
  EXPECT_NEAR(estimated.reference_floor, 0.73 - 0.93, 1e-12);

  // Axis scale: component-wise about the same origin.
  RetargetOptions axis = with_root(RootMode::Kind::kAxisScale);
  axis.root.axis_scale = Vec3(2.0, 0.5, 1.0);
  const test::RetargetRun scaled = run_retarget(ref, clip, target, axis, nullptr, nullptr, &ground);
  EXPECT_LE((scaled.motion.root_translations[1] - Vec3(3.0, 0.565, 2.0)).norm(), 1e-12);
  EXPECT_LE((scaled.motion.root_translations[2] - Vec3(0.0, 0.365, 4.0)).norm(), 1e-12);
  EXPECT_NEAR(make_root_map(scaled.plan, ground).target_floor, 0.05, 1e-15);
}

// The stride ratio pairs thigh and shin through the mapping, whatever else the legs hold:
// a target with a deeper hip drop, a higher ankle and a thigh split by a twist joint the
// reference lacks (unmapped), onto which the pelvis heights say another ratio.
TEST(Transfer, StrideRatioIsThighPlusShinThroughTheMapping) {
  const Skeleton ref = make_humanoid();
  SkeletonDesc desc = ref.to_desc();
  desc.name = "long_shins";
  for (const std::string side : {"Left", "Right"}) {
    const double x = side == "Left" ? 1.0 : -1.0;
    for (JointDesc& j : desc.joints) {
      if (j.name == side + "UpperLeg") j.offset = Vec3(x * 0.09, -0.15, 0);  // hip drop 0.05 -> 0.15
      if (j.name == side + "LowerLeg") {
        j.parent = side + "ThighTwist";
        j.offset = Vec3(0, -0.25, 0);
      }
      if (j.name == side + "Foot") j.offset = Vec3(0, -0.50, 0);  // shin 0.40 -> 0.50
      if (j.name == side + "Toes") j.offset = Vec3(0, -0.16, 0.12);  // ankle 0.06 -> 0.16 above the toes
    }
    const auto upper = std::find_if(desc.joints.begin(), desc.joints.end(),
                                    [&](const JointDesc& j) { return j.name == side + "UpperLeg"; });
    desc.joints.insert(upper + 1, JointDesc{side + "ThighTwist", side + "UpperLeg", Vec3(0, -0.20, 0), std::nullopt});
  }
  const Skeleton target = test::build_or_die(desc);
  Motion clip = make_rest_motion(ref, 2, 30.0);
  clip.root_translations = {Vec3(0.0, 0.93, 0.0), Vec3(1.0, 0.83, 2.0)};
  ClipGround ground;  // floor at 0
  const test::RetargetRun run =
      run_retarget(ref, clip, target, with_root(RootMode::Kind::kLegRatio), nullptr, nullptr, &ground);
  ASSERT_FALSE(run.plan.mapping.is_mapped(*target.find("LeftThighTwist")));
  const double ref_thigh_shin = std::hypot(0.42, 0.01) + std::hypot(0.40, 0.01);
  EXPECT_NEAR(run.plan.stride_ratio, (0.20 + 0.25 + 0.50) / ref_thigh_shin, 1e-12);
  const std::optional<ThighShin> legs = thigh_shin_lengths(ref, target, run.plan.mapping);
  ASSERT_TRUE(legs.has_value());
  EXPECT_NEAR(legs->target, 2 * 0.95, 1e-12);
  EXPECT_NEAR(legs->reference, 2 * ref_thigh_shin, 1e-12);
  // Pelvis heights (1.26 over 0.93, with the reference's slant) give another ratio, which
  // sizes the height above the floor only.
  EXPECT_GT(run.plan.leg_ratio - run.plan.stride_ratio, 0.05);
  const Vec3 moved = run.motion.root_translations[1];
  EXPECT_NEAR(moved.x(), run.plan.stride_ratio * 1.0, 1e-12);
  EXPECT_NEAR(moved.z(), run.plan.stride_ratio * 2.0, 1e-12);
  EXPECT_NEAR(moved.y(), run.plan.leg_ratio * 0.83, 1e-12);
  // The way back is the reciprocal.
  const test::RetargetRun back = run_retarget(target, run.motion, ref, with_root(RootMode::Kind::kLegRatio));
  EXPECT_NEAR(run.plan.stride_ratio * back.plan.stride_ratio, 1.0, 1e-12);
}

// A translated joint below the root (a 6-channel rig's) keeps its place on the body: the
// reference's vector from the root to it is scaled by the leg ratio on every axis, as a
// shape; only the root travels by the stride (a per-axis scale would tilt that vector).
TEST(Transfer, ATranslatedJointBelowTheRootIsPlacedFromIt) {
  const Skeleton ref = make_humanoid();
  ScaleSpec spec;
  spec.entries = {{"legs", 0.5}};
  const Skeleton target = *scale_skeleton(ref, nullptr, spec);
  Motion clip = make_humanoid_motion(ref, 4, 20);
  const auto nj = static_cast<size_t>(ref.num_joints());
  const JointIndex spine = *ref.find("Spine");
  clip.translation_animated.assign(nj, 0);
  clip.translation_animated[static_cast<size_t>(spine)] = 1;
  clip.joint_translations.resize(static_cast<size_t>(clip.num_frames()) * nj);
  for (long long f = 0; f < clip.num_frames(); ++f)
    for (JointIndex k = 0; k < ref.num_joints(); ++k)
      clip.joint_translations[static_cast<size_t>(f) * nj + static_cast<size_t>(k)] =
          ref.offset(k) + (k == spine ? Vec3(0.01 * double(f), 0.05, -0.02) : Vec3::Zero());
  const test::RetargetRun run = run_retarget(ref, clip, target, with_root(RootMode::Kind::kLegRatio));
  ASSERT_GT(std::abs(run.plan.leg_ratio - run.plan.stride_ratio), 0.05);
  const JointIndex hips = *target.find("Hips");
  for (long long f = 0; f < clip.num_frames(); ++f) {
    const Vec3 want = run.plan.leg_ratio * (run.reference_poses.position(f, spine) - run.reference_poses.position(f, 0));
    EXPECT_LE((run.poses.position(f, spine) - run.poses.position(f, hips) - want).norm(), 1e-12) << "frame " << f;
  }
}

// A Z-up capture whose rest pose stands along +Y (its root turns it upright on every frame)
// is measured standing along +Y, as its Y-up twin is; by bone lengths (feet, toes and hip
// offsets counted as leg) the legs x0.5 body got another ratio.
TEST(Transfer, ARestStandingAlongAnotherAxisIsMeasuredAlongIt) {
  SkeletonDesc desc = test::humanoid_desc();
  desc.up_axis = Axis::kZ;
  const Skeleton z_up = test::build_or_die(desc);
  ASSERT_FALSE(rest_pose_stands(z_up));
  ScaleSpec spec;
  spec.entries = {{"legs", 0.5}};
  const Skeleton y_up = make_humanoid();
  const Skeleton target = *scale_skeleton(y_up, nullptr, spec);
  const Motion clip = make_humanoid_motion(z_up, 3, 10);
  const test::RetargetRun run = run_retarget(z_up, clip, target, with_root(RootMode::Kind::kLegRatio));
  EXPECT_NEAR(run.plan.leg_ratio, leg_length(target) / leg_length(y_up), 1e-12);
  EXPECT_GT(std::abs(run.plan.leg_ratio - leg_chain_length(target) / leg_chain_length(y_up)), 0.01);
}

TEST(Transfer, EstimateGroundIgnoresAFewBadFrames) {
  const Skeleton ref = make_humanoid();
  Motion clip = make_rest_motion(ref, 200, 30.0);
  for (auto& t : clip.root_translations) t = Vec3(0, 0.93 + 0.25, 0);
  clip.root_translations[17].y() = -50.0;  // one glitched frame
  const Poses poses = compute_poses(ref, clip);
  Result<JointMapping> m = map_joints(ref, nullptr, ref, nullptr);
  Result<RetargetPlan> plan = build_plan(ref, ref, *m, {}, &clip);
  ASSERT_TRUE(plan.ok());
  EXPECT_NEAR(estimate_ground(*plan, clip, poses).reference_floor, 0.25, 1e-12);
}

TEST(Transfer, StaticRootReferenceOntoMovingRootTarget) {
  // Reference carries the body on Hips under a static Root; the target's Hips is its root.
  const Skeleton ref = make_humanoid(true), target = make_humanoid(false);
  const Motion clip = make_humanoid_motion(ref, 4, 30);
  const test::RetargetRun run = run_retarget(ref, clip, target, with_root(RootMode::Kind::kCopy));
  EXPECT_FALSE(run.motion.has_joint_translations());
  std::vector<Vec3> x = positions_of(ref, clip);
  double worst = 0;
  for (long long f = 0; f < clip.num_frames(); ++f)
    for (JointIndex k = 0; k < target.num_joints(); ++k)
      worst = std::max(worst, (run.poses.position(f, k) - x[static_cast<size_t>(f * ref.num_joints() + k + 1)]).norm());
  EXPECT_LE(worst, 1e-9);
}

TEST(Transfer, UpAxisChangeRotatesTheReferenceWorld) {
  const Skeleton ref = make_humanoid();
  const Quat w(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));  // Y-up -> Z-up
  SkeletonDesc desc = ref.to_desc();
  desc.name = "zup";
  desc.up_axis = Axis::kZ;
  for (JointDesc& j : desc.joints) {
    j.offset = w * j.offset;
    if (j.end_site) j.end_site = w * *j.end_site;
  }
  const Skeleton zup = test::build_or_die(desc);
  const Motion clip = make_humanoid_motion(ref, 8, 30);
  const std::vector<Vec3> x = positions_of(ref, clip);
  // (Only with rest alignment: "none" copies local rotations, which needs identical rest
  // offsets, and these are rotated.)
  for (const auto align : {RestAlignment::kBoneDirection}) {
    const test::RetargetRun run = run_retarget(ref, clip, zup, with_root(RootMode::Kind::kLegRatio, align));
    EXPECT_TRUE(test::quat_near(run.plan.world_from_reference, w, 1e-15));
    double worst = 0;
    for (size_t i = 0; i < x.size(); ++i) worst = std::max(worst, (run.poses.positions[i] - w * x[i]).norm());
    EXPECT_LE(worst, 1e-9) << "align " << int(align);
    EXPECT_NEAR(run.metrics.root_height_ratio, 1.0, 1e-9);
  }
}

Skeleton scaled(const Skeleton& ref, const std::string& part, double factor) {
  ScaleSpec spec;
  spec.entries = {{part, factor}};
  return *scale_skeleton(ref, nullptr, spec);
}

// The same transferred motion, bit for bit (rotations canonical and unit).
void expect_same_transfer(const Motion& got, const Motion& want) {
  ASSERT_EQ(got.local_rotations.size(), want.local_rotations.size());
  for (size_t i = 0; i < got.local_rotations.size(); ++i) {
    ASSERT_EQ(got.local_rotations[i].coeffs(), want.local_rotations[i].coeffs()) << i;
    ASSERT_GE(got.local_rotations[i].w(), 0.0) << i;
    ASSERT_NEAR(got.local_rotations[i].squaredNorm(), 1.0, 1e-15) << i;
  }
  EXPECT_EQ(got.root_translations, want.root_translations);
  EXPECT_EQ(got.joint_translations, want.joint_translations);
}

TEST(Transfer, ShardedRangesEqualOneRangeBitForBit) {
  // Moving root: the 8-frame lane path (ranges that start and end inside a lane block);
  // static root (a translated Hips): the per-frame path.
  for (const bool static_root : {false, true}) {
    SCOPED_TRACE(static_root ? "static root" : "moving root");
    const Skeleton ref = make_humanoid(static_root);
    const Skeleton target = scaled(ref, "arms", 1.3);
    const Motion clip = make_humanoid_motion(ref, 12, 37);
    const test::RetargetRun whole = run_retarget(ref, clip, target);
    Motion sharded = make_target_motion(whole.plan, clip);
    for (const FrameRange r : {FrameRange{20, 17}, FrameRange{0, 5}, FrameRange{5, 3}, FrameRange{8, 12}})
      ASSERT_TRUE(transfer(whole.plan, clip, whole.reference_poses, whole.ground, r, sharded).ok());
    expect_same_transfer(sharded, whole.motion);
  }
}

TEST(Transfer, BoneDirectionNeedsNoReferenceLocalRotations) {
  // The pipeline releases them once the reference's poses exist: the same bits without
  // them, on both paths (moving root: lanes; static root: per frame). The mode that copies
  // them still needs them.
  for (const bool static_root : {false, true}) {
    SCOPED_TRACE(static_root ? "static root" : "moving root");
    const Skeleton ref = make_humanoid(static_root);
    const Skeleton target = scaled(ref, "legs", 1.2);
    const Motion clip = make_humanoid_motion(ref, 3, 21);
    const test::RetargetRun whole = run_retarget(ref, clip, target);
    Motion released = clip;
    LargeVector<Quat>().swap(released.local_rotations);
    Motion out = make_target_motion(whole.plan, released);
    const Status s = transfer(whole.plan, released, whole.reference_poses, whole.ground, {0, 21}, out);
    ASSERT_TRUE(s.ok()) << s.to_string();
    expect_same_transfer(out, whole.motion);

    const test::RetargetRun copied =
        run_retarget(ref, clip, target, with_root(RootMode::Kind::kLegRatio, RestAlignment::kNone));
    Motion copied_out = make_target_motion(copied.plan, released);
    EXPECT_FALSE(transfer(copied.plan, released, copied.reference_poses, copied.ground, {0, 21}, copied_out).ok());
    released.local_rotations.resize(clip.local_rotations.size() - 1);  // not empty: still checked
    EXPECT_FALSE(transfer(whole.plan, released, whole.reference_poses, whole.ground, {0, 21}, out).ok());
  }
}

TEST(Transfer, RejectsMismatchedSizes) {
  const Skeleton ref = make_humanoid(true);
  const Motion clip = make_humanoid_motion(ref, 1, 10);
  const test::RetargetRun run = run_retarget(ref, clip, ref);
  Motion out = make_rest_motion(ref, 10, 30.0);  // no joint_translations, but Hips is translated
  Status s = transfer(run.plan, clip, run.reference_poses, run.ground, {0, 10}, out);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("make_target_motion"), std::string::npos) << s.to_string();
  out = make_target_motion(run.plan, clip);
  EXPECT_FALSE(transfer(run.plan, clip, run.reference_poses, run.ground, {5, 6}, out).ok());
  Poses short_poses = run.reference_poses;
  short_poses.positions.pop_back();
  EXPECT_FALSE(transfer(run.plan, clip, short_poses, run.ground, {0, 10}, out).ok());
  Motion wrong = make_target_motion(run.plan, slice_motion(clip, {0, 9}));
  EXPECT_FALSE(transfer(run.plan, clip, run.reference_poses, run.ground, {0, 9}, wrong).ok());
  EXPECT_TRUE(transfer(run.plan, clip, run.reference_poses, run.ground, {3, 0}, out).ok());
}

TEST(BuildPlan, RejectsBadOptionsAndMappings) {
  const Skeleton ref = make_humanoid();
  Result<JointMapping> m = map_joints(ref, nullptr, ref, nullptr);
  ASSERT_TRUE(m.ok());
  RetargetOptions first;
  first.reference_neutral_first_frame = true;
  EXPECT_FALSE(build_plan(ref, ref, *m, first, nullptr).ok());
  RetargetOptions axis = with_root(RootMode::Kind::kAxisScale);
  axis.root.axis_scale = Vec3(1, 0, 1);
  EXPECT_FALSE(build_plan(ref, ref, *m, axis, nullptr).ok());
  JointMapping bad = *m;
  bad.reference_of_target[3] = 99;
  Result<RetargetPlan> p = build_plan(ref, ref, bad, {}, nullptr);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("\"Neck\" maps to reference joint 99"), std::string::npos)
      << p.status().message();
  bad.reference_of_target.pop_back();
  EXPECT_FALSE(build_plan(ref, ref, bad, {}, nullptr).ok());
}

}  // namespace
}  // namespace motionmill
