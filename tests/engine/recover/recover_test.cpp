// Algorithm 1: rotations recovered from positions reproduce the positions (rigid input),
// report bone-length variation (noisy input), and reject bad input with named frame/joint.

#include "engine/recover/recover.h"

#include <gtest/gtest.h>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "io/bvh/bvh_reader.h"
#include "tests/engine/retarget/humanoid_fixture.h"

namespace motionmill {
namespace {

using test::make_humanoid;
using test::make_humanoid_motion;
using test::max_distance;
using test::positions_of;

TEST(RecoverRotations, KnownAnswerTwoBoneArm) {
  // Shoulder -> elbow -> wrist; the elbow bent 90 degrees about z at frame 0 of the input.
  SkeletonDesc desc;
  desc.name = "arm";
  desc.joints = {{"Shoulder", "", Vec3::Zero(), {}}, {"Elbow", "Shoulder", Vec3::Zero(), {}},
                 {"Wrist", "Elbow", Vec3::Zero(), {}}};
  const std::vector<Vec3> neutral = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  const std::vector<Vec3> posed = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0)};
  RecoverOptions options;
  options.neutral_positions = neutral;
  Result<RecoveredMotion> r = recover_rotations(desc, posed, 30.0, options);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_TRUE(r->skeleton.offset(1).isApprox(Vec3(1, 0, 0)));
  EXPECT_TRUE(test::quat_near(r->motion.rotation(0, 0), Quat::Identity(), 1e-12));
  EXPECT_TRUE(test::quat_near(r->motion.rotation(0, 1), Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())), 1e-12));
  EXPECT_TRUE(test::quat_near(r->motion.rotation(0, 2), Quat::Identity(), 1e-12));  // leaf: parent's rotation
  EXPECT_DOUBLE_EQ(r->bone_length_variation[2], 0.0);
}

TEST(RecoverRotations, RoundTripOnRandomHumanoidMotions) {
  const Skeleton body = make_humanoid();
  const double height = skeleton_height(body);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Motion clip = make_humanoid_motion(body, seed, 40);
    const std::vector<Vec3> x = positions_of(body, clip);
    const std::vector<Vec3> rest = body.rest_positions();
    RecoverOptions options;
    options.neutral_positions = rest;
    Result<RecoveredMotion> r = recover_rotations(body.to_desc(), x, clip.fps, options);
    ASSERT_TRUE(r.ok()) << r.status().to_string();
    EXPECT_LE(max_distance(positions_of(r->skeleton, r->motion), x), 1e-6 * height);
    for (JointIndex j = 0; j < body.num_joints(); ++j) {
      EXPECT_LE((r->skeleton.offset(j) - body.offset(j)).norm(), 1e-12);
      EXPECT_LE(r->bone_length_variation[static_cast<size_t>(j)], 1e-9);
    }
    // Joints with two or more children have their full rotation determined: it must be
    // the original global rotation.
    const Poses original = compute_poses(body, clip), recovered = compute_poses(r->skeleton, r->motion);
    for (long long f = 0; f < clip.num_frames(); ++f) {
      for (JointIndex j : {0, 2}) {  // Hips, Chest
        EXPECT_TRUE(test::quat_near(recovered.global_rotation(f, j), original.global_rotation(f, j), 1e-9));
      }
    }
  }
}

TEST(RecoverRotations, FirstFrameNeutralReproducesPositions) {
  const Skeleton body = make_humanoid();
  const Motion clip = make_humanoid_motion(body, 11, 30);
  const std::vector<Vec3> x = positions_of(body, clip);
  Result<RecoveredMotion> r = recover_rotations(body.to_desc(), x, clip.fps);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_LE(max_distance(positions_of(r->skeleton, r->motion), x), 1e-6 * skeleton_height(body));
  // Frame 0 is the neutral: all rotations identity.
  for (JointIndex j = 0; j < body.num_joints(); ++j)
    EXPECT_TRUE(test::quat_near(r->motion.rotation(0, j), Quat::Identity(), 1e-12));
}

TEST(RecoverRotations, BoneDirectionsMatchAndVariationReportedForNoisyInput) {
  const Skeleton body = make_humanoid();
  const Motion clip = make_humanoid_motion(body, 3, 20);
  std::vector<Vec3> x = positions_of(body, clip);
  std::mt19937_64 rng(99);
  for (size_t i = static_cast<size_t>(body.num_joints()); i < x.size(); ++i) x[i] += test::random_vec(rng, 0.01);
  const std::vector<Vec3> rest = body.rest_positions();
  RecoverOptions options;
  options.neutral_positions = rest;
  Result<RecoveredMotion> r = recover_rotations(body.to_desc(), x, clip.fps, options);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  double max_var = 0;
  for (double v : r->bone_length_variation) max_var = std::max(max_var, v);
  EXPECT_GT(max_var, 1e-3);
  EXPECT_LT(max_var, 1.0);
  EXPECT_EQ(r->bone_length_variation[0], 0.0);
  // Single-child bones point exactly at the noisy child (direction, not length).
  const std::vector<Vec3> y = positions_of(r->skeleton, r->motion);
  const auto nj = static_cast<size_t>(body.num_joints());
  for (long long f = 0; f < clip.num_frames(); ++f) {
    for (JointIndex j = 1; j < body.num_joints(); ++j) {
      const JointIndex p = body.parent(j);
      if (body.children(p).size() != 1) continue;
      const size_t o = static_cast<size_t>(f) * nj;
      const Vec3 a = y[o + static_cast<size_t>(j)] - y[o + static_cast<size_t>(p)];
      const Vec3 b = x[o + static_cast<size_t>(j)] - x[o + static_cast<size_t>(p)];
      EXPECT_LE(a.normalized().cross(b.normalized()).norm(), 1e-9) << "frame " << f << " joint " << body.joint_name(j);
    }
  }
}

TEST(RecoverRotations, MedianLengthsIgnoreANoisyNeutralFrame) {
  const Skeleton body = make_humanoid();
  const Motion clip = make_humanoid_motion(body, 5, 31);
  std::vector<Vec3> x = positions_of(body, clip);
  // A keypoint glitch in the neutral frame: one forearm 30% too long (its hand moved out
  // along the bone, so the bone's direction is still right).
  const JointIndex hand = *body.find("LeftHand");
  const JointIndex elbow = body.parent(hand);
  ASSERT_TRUE(body.children(hand).empty());
  Vec3& hand_x = x[static_cast<size_t>(hand)];
  const Vec3& elbow_x = x[static_cast<size_t>(elbow)];
  hand_x = elbow_x + 1.3 * (hand_x - elbow_x);
  const double length = body.offset(hand).norm();

  Result<RecoveredMotion> first_frame = recover_rotations(body.to_desc(), x, clip.fps);
  ASSERT_TRUE(first_frame.ok()) << first_frame.status().to_string();
  EXPECT_NEAR(first_frame->skeleton.offset(hand).norm(), 1.3 * length, 1e-12);

  RecoverOptions options;
  options.median_lengths = true;
  Result<RecoveredMotion> median = recover_rotations(body.to_desc(), x, clip.fps, options);
  ASSERT_TRUE(median.ok()) << median.status().to_string();
  for (JointIndex j = 1; j < body.num_joints(); ++j)
    EXPECT_NEAR(median->skeleton.offset(j).norm(), body.offset(j).norm(), 1e-12) << body.joint_name(j);
  // Every other frame is reproduced exactly; the glitched frame keeps its directions.
  const std::vector<Vec3> y = positions_of(median->skeleton, median->motion);
  const size_t nj = static_cast<size_t>(body.num_joints());
  EXPECT_LE(max_distance(std::span<const Vec3>(y).subspan(nj), std::span<const Vec3>(x).subspan(nj)),
            1e-6 * skeleton_height(body));
  EXPECT_NEAR(median->bone_length_variation[static_cast<size_t>(hand)], 0.3, 1e-9);
}

TEST(RecoverRotations, TypicalNeutralFrameSkipsAGlitchedFirstFrame) {
  const Skeleton body = make_humanoid();
  const Motion clip = make_humanoid_motion(body, 8, 25);
  std::vector<Vec3> x = positions_of(body, clip);
  RecoverOptions options;
  options.typical_neutral_frame = true;
  Result<RecoveredMotion> clean = recover_rotations(body.to_desc(), x, clip.fps, options);
  ASSERT_TRUE(clean.ok());
  EXPECT_EQ(clean->neutral_frame, 0);  // a sound first frame stays the neutral

  // A keypoint missing in frame 0, written as (0, 0, 0).
  const JointIndex elbow = *body.find("RightLowerArm");
  x[static_cast<size_t>(elbow)] = Vec3::Zero();
  Result<RecoveredMotion> first = recover_rotations(body.to_desc(), x, clip.fps);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->neutral_frame, 0);
  EXPECT_GT(std::abs(first->skeleton.offset(elbow).norm() - body.offset(elbow).norm()), 0.1);
  Result<RecoveredMotion> typical = recover_rotations(body.to_desc(), x, clip.fps, options);
  ASSERT_TRUE(typical.ok());
  EXPECT_GT(typical->neutral_frame, 0);
  for (JointIndex j = 1; j < body.num_joints(); ++j)
    EXPECT_NEAR(typical->skeleton.offset(j).norm(), body.offset(j).norm(), 1e-12) << body.joint_name(j);
  const size_t nj = static_cast<size_t>(body.num_joints());
  const std::vector<Vec3> y = positions_of(typical->skeleton, typical->motion);
  EXPECT_LE(max_distance(std::span<const Vec3>(y).subspan(nj), std::span<const Vec3>(x).subspan(nj)),
            1e-6 * skeleton_height(body));
  for (JointIndex j = 0; j < body.num_joints(); ++j)
    EXPECT_TRUE(test::quat_near(typical->motion.rotation(typical->neutral_frame, j), Quat::Identity(), 1e-12));
}

TEST(RecoverRotations, EndSitesFollowTheirBoneIntoAnotherUnitAndUpAxis) {
  // The topology: a Y-up leg in metres whose ankle tip is 5 cm down and 10 cm forward.
  SkeletonDesc desc;
  desc.joints = {{"Hip", "", Vec3(0, 0.9, 0), {}},
                 {"Knee", "Hip", Vec3(0, -0.4, 0), {}},
                 {"Ankle", "Knee", Vec3(0, -0.4, 0), Vec3(0, -0.05, 0.1)}};
  // The clip: Z up, in millimetres, a leg of 0.8 m standing straight.
  const std::vector<Vec3> x = {Vec3(0, 0, 900), Vec3(0, 0, 500), Vec3(0, 0, 100)};
  Result<RecoveredMotion> r = recover_rotations(desc, x, 30.0);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const std::optional<Vec3>& tip = r->skeleton.end_site(2);
  ASSERT_TRUE(tip.has_value());
  EXPECT_NEAR(tip->z(), -50.0, 1e-9);  // still below the ankle, scaled by 1000
  EXPECT_NEAR(tip->norm(), 1000.0 * Vec3(0, -0.05, 0.1).norm(), 1e-9);
  // A neutral that is the topology's own rest pose keeps the end sites bit for bit.
  const Skeleton body = make_humanoid();
  Result<RecoveredMotion> same = recover_rotations(body.to_desc(), body.rest_positions(), 30.0);
  ASSERT_TRUE(same.ok());
  for (JointIndex j = 0; j < body.num_joints(); ++j) EXPECT_EQ(same->skeleton.end_site(j), body.end_site(j));
  // A neutral facing another way (a clip's first frame): the tips turn with the body.
  const Quat turn(Eigen::AngleAxisd(2.5, Vec3::UnitY()));
  std::vector<Vec3> turned = body.rest_positions();
  for (Vec3& p : turned) p = turn * p;
  Result<RecoveredMotion> facing = recover_rotations(body.to_desc(), turned, 30.0);
  ASSERT_TRUE(facing.ok());
  for (JointIndex j = 0; j < body.num_joints(); ++j) {
    if (!body.end_site(j)) continue;
    ASSERT_TRUE(facing->skeleton.end_site(j).has_value());
    EXPECT_LE((*facing->skeleton.end_site(j) - turn * *body.end_site(j)).norm(), 1e-12) << body.joint_name(j);
  }
}

TEST(RecoverRotations, ZeroFramesIsValid) {
  const Skeleton body = make_humanoid();
  Result<RecoveredMotion> r = recover_rotations(body.to_desc(), {}, 30.0);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->motion.num_frames(), 0);
  EXPECT_EQ(r->skeleton.num_joints(), body.num_joints());
}

TEST(RecoverRotations, RejectsBadInput) {
  const Skeleton body = make_humanoid();
  const SkeletonDesc desc = body.to_desc();
  const std::vector<Vec3> x = positions_of(body, make_humanoid_motion(body, 1, 3));

  std::vector<Vec3> short_x(x.begin(), x.end() - 1);
  Result<RecoveredMotion> r = recover_rotations(desc, short_x, 30.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a multiple of 21"), std::string::npos) << r.status().to_string();

  std::vector<Vec3> nan_x = x;
  nan_x[2 * 21 + 4].y() = std::nan("");
  r = recover_rotations(desc, nan_x, 30.0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().context().frame, 2);
  EXPECT_EQ(r.status().context().joint, "Head");
  EXPECT_NE(r.status().to_string().find("frame 2"), std::string::npos) << r.status().to_string();

  const std::vector<Vec3> bad_neutral(5, Vec3::Zero());
  RecoverOptions options;
  options.neutral_positions = bad_neutral;
  r = recover_rotations(desc, x, 30.0, options);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("neutral_positions: size 5, need 21"), std::string::npos);

  std::vector<Vec3> coincident = body.rest_positions();
  coincident[6] = coincident[5];  // LeftUpperArm on LeftShoulder
  options.neutral_positions = coincident;
  r = recover_rotations(desc, x, 30.0, options);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("\"LeftShoulder\" and \"LeftUpperArm\""), std::string::npos)
      << r.status().to_string();
  options.allow_coincident_joints = true;
  EXPECT_TRUE(recover_rotations(desc, x, 30.0, options).ok());

  EXPECT_FALSE(recover_rotations(desc, x, 0.0).ok());
  EXPECT_FALSE(recover_rotations(desc, x, std::nan("")).ok());
}

// Real clips: FK of the file -> recover -> FK reproduces every joint position.
TEST(RecoverRotations, RoundTripOnBvhFixtures) {
  const std::vector<std::string> files = test::bvh_fixture_files();
  if (files.empty()) GTEST_SKIP() << "no BVH fixtures (tests/data/bvh or $MOTIONMILL_BVH_DIR)";
  int tested = 0;
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    io::BvhReadOptions read_options;
    read_options.ignore_non_root_positions = path.find("nonstd_") != std::string::npos;
    Result<io::BvhData> bvh = io::read_bvh(path, read_options);
    ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
    // Animated non-root translations stretch bones: not rigid input, so not exact.
    if (bvh->motion.has_joint_translations()) continue;
    // At most 300 frames per clip keeps the suite fast.
    const Motion clip = slice_motion(bvh->motion, {0, std::min<long long>(300, bvh->motion.num_frames())});
    const std::vector<Vec3> x = positions_of(bvh->skeleton, clip);
    const std::vector<Vec3> rest = bvh->skeleton.rest_positions();
    RecoverOptions options;
    options.neutral_positions = rest;
    options.allow_coincident_joints = true;  // CMU: LHipJoint at the Hips
    Result<RecoveredMotion> r = recover_rotations(bvh->skeleton.to_desc(), x, clip.fps, options);
    ASSERT_TRUE(r.ok()) << r.status().to_string();
    const double height = std::max(skeleton_size(bvh->skeleton), 1e-12);
    EXPECT_LE(max_distance(positions_of(r->skeleton, r->motion), x), 1e-6 * height);
    for (double v : r->bone_length_variation) EXPECT_LE(v, 1e-9);
    ++tested;
  }
  EXPECT_GE(tested, 10);
}

}  // namespace
}  // namespace motionmill
