// measure_retarget against a plain re-derivation of its contract (std::atan2, one bone at
// a time) on a real clip: identity retargets (angles ~1e-13 deg, the normal case) and a
// perturbed target (angles of degrees). The ground overload, and any thread count, give
// the same bits.

#include "engine/metrics/retarget_metrics.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "tests/common/test_util.h"
#include "tests/engine/retarget/retarget_helpers.h"

namespace motionmill {
namespace {

std::int64_t ulp_distance(double a, double b) {
  if (a == b) return 0;
  if (std::signbit(a) != std::signbit(b)) return std::numeric_limits<std::int64_t>::max();
  const auto ia = std::bit_cast<std::int64_t>(std::fabs(a)), ib = std::bit_cast<std::int64_t>(std::fabs(b));
  return ia > ib ? ia - ib : ib - ia;
}

// The contract of retarget_metrics.h, written out directly with std::atan2.
struct Expected {
  double max_bone = 0, mean_dir = 0, max_dir = 0;
  std::vector<double> per_frame;
};
Expected expected_metrics(const RetargetPlan& plan, const Poses& ref_poses, const Motion& target,
                          const Poses& tgt_poses) {
  const Skeleton& ref = *plan.reference;
  const Skeleton& tgt = *plan.target;
  const double tiny = 1e-9 * std::max({skeleton_size(tgt), skeleton_size(ref), 1e-300});
  const Mat3 w = plan.world_from_reference.toRotationMatrix();
  Expected e;
  double sum = 0;
  long long count = 0;
  for (long long f = 0; f < target.num_frames(); ++f) {
    double frame_max = 0;
    for (JointIndex k = 1; k < tgt.num_joints(); ++k) {
      const bool translated = !target.translation_animated.empty() && target.translation_animated[static_cast<size_t>(k)];
      if (translated) continue;
      const double rest = tgt.offset(k).norm();
      if (rest > tiny) {
        const double len = (tgt_poses.position(f, k) - tgt_poses.position(f, tgt.parent(k))).norm();
        e.max_bone = std::max(e.max_bone, std::abs(len - rest) / rest);
      }
      const JointIndex a = plan.mapping.mapped_ancestor(tgt, k);
      const JointIndex rk = plan.mapping.reference_of_target[static_cast<size_t>(k)];
      if (rk == kNoParent || a == kNoParent) continue;
      const JointIndex ra = plan.mapping.reference_of_target[static_cast<size_t>(a)];
      const Vec3 t = tgt_poses.position(f, k) - tgt_poses.position(f, a);
      const Vec3 r = w * (ref_poses.position(f, rk) - ref_poses.position(f, ra));
      if (t.norm() <= tiny || r.norm() <= tiny) continue;
      const double deg = std::atan2(t.cross(r).norm(), t.dot(r)) * 180.0 / std::numbers::pi;
      sum += deg;
      ++count;
      frame_max = std::max(frame_max, deg);
    }
    e.per_frame.push_back(frame_max);
    e.max_dir = std::max(e.max_dir, frame_max);
  }
  if (count > 0) e.mean_dir = sum / static_cast<double>(count);
  return e;
}

void expect_matches(const RetargetMetrics& got, const Expected& want, std::int64_t max_ulp) {
  EXPECT_EQ(got.max_bone_length_error, want.max_bone);  // no angle involved: same bits
  EXPECT_LE(ulp_distance(got.max_direction_error_deg, want.max_dir), max_ulp)
      << got.max_direction_error_deg << " vs " << want.max_dir;
  // The mean of values each within max_ulp is within max_ulp (plus the sum's rounding).
  EXPECT_NEAR(got.mean_direction_error_deg, want.mean_dir, 1e-14 * want.mean_dir);
  ASSERT_EQ(got.max_direction_error_deg_per_frame.size(), want.per_frame.size());
  std::int64_t worst = 0;
  for (size_t f = 0; f < want.per_frame.size(); ++f)
    worst = std::max(worst, ulp_distance(got.max_direction_error_deg_per_frame[f], want.per_frame[f]));
  EXPECT_LE(worst, max_ulp);
}

void expect_same_bits(const RetargetMetrics& a, const RetargetMetrics& b) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.max_bone_length_error), std::bit_cast<std::uint64_t>(b.max_bone_length_error));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.mean_direction_error_deg),
            std::bit_cast<std::uint64_t>(b.mean_direction_error_deg));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.max_direction_error_deg), std::bit_cast<std::uint64_t>(b.max_direction_error_deg));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.root_height_ratio), std::bit_cast<std::uint64_t>(b.root_height_ratio));
  EXPECT_EQ(a.max_direction_error_deg_per_frame, b.max_direction_error_deg_per_frame);
}

class RetargetMetricsOnWalk : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<io::BvhData> bvh = io::read_bvh(test::data_path("bvh/cmu_12_01_walk_cgspeed.bvh"));
    ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
    skeleton_ = bvh->skeleton;
    // 4096 + 904 frames: two parallel blocks, the second with a partial chunk.
    const long long frames = std::min<long long>(5000, bvh->motion.num_frames());
    clip_ = slice_motion(bvh->motion, {0, frames});
    while (clip_.num_frames() < 5000) {  // repeat the clip to cross a block boundary
      const Motion more = slice_motion(bvh->motion, {0, std::min<long long>(5000 - clip_.num_frames(), frames)});
      clip_.root_translations.insert(clip_.root_translations.end(), more.root_translations.begin(),
                                     more.root_translations.end());
      clip_.local_rotations.insert(clip_.local_rotations.end(), more.local_rotations.begin(),
                                   more.local_rotations.end());
      if (clip_.has_joint_translations())
        clip_.joint_translations.insert(clip_.joint_translations.end(), more.joint_translations.begin(),
                                        more.joint_translations.end());
    }
  }
  Skeleton skeleton_;
  Motion clip_;
};

TEST_F(RetargetMetricsOnWalk, IdentityRetargetMatchesStdAtan2) {
  const test::RetargetRun run = test::run_retarget(skeleton_, clip_, skeleton_);
  ASSERT_EQ(run.metrics.max_direction_error_deg_per_frame.size(), static_cast<size_t>(clip_.num_frames()));
  // Identity: the angles are rounding noise, ~1e-13 deg, and must stay that (not 0).
  EXPECT_LT(run.metrics.max_direction_error_deg, 1e-9);
  EXPECT_GT(run.metrics.max_direction_error_deg, 0.0);
  expect_matches(run.metrics, expected_metrics(run.plan, run.reference_poses, run.motion, run.poses), 4);
  EXPECT_NEAR(run.metrics.root_height_ratio, 1.0, 1e-12);
}

TEST_F(RetargetMetricsOnWalk, PerturbedTargetMatchesStdAtan2) {
  test::RetargetRun run = test::run_retarget(skeleton_, clip_, skeleton_);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);  // radians per axis
  for (Quat& q : run.motion.local_rotations)
    q = (q * Quat(Eigen::AngleAxisd(noise(rng), Vec3::UnitX())) * Quat(Eigen::AngleAxisd(noise(rng), Vec3::UnitZ())))
            .normalized();
  const Poses poses = compute_poses(skeleton_, run.motion);
  const RetargetMetrics m = measure_retarget(run.plan, run.reference_poses, run.motion, poses);
  EXPECT_GT(m.mean_direction_error_deg, 1.0);
  EXPECT_LT(m.max_direction_error_deg, 180.0);
  expect_matches(m, expected_metrics(run.plan, run.reference_poses, run.motion, poses), 4);
}

// Bones shorter than `tiny` in some frames (a reference chain collapsed, a target bone
// collapsed) are skipped in those frames only: in every SIMD lane and in the chunk tail.
TEST_F(RetargetMetricsOnWalk, CollapsedBonesAreSkippedFrameByFrame) {
  test::RetargetRun run = test::run_retarget(skeleton_, clip_, skeleton_);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (Quat& q : run.motion.local_rotations) q = (q * Quat(Eigen::AngleAxisd(noise(rng), Vec3::UnitX()))).normalized();
  Poses poses = compute_poses(skeleton_, run.motion);
  const int n = skeleton_.num_joints();
  const JointIndex knee = *skeleton_.find("LeftLeg"), hip = skeleton_.parent(knee);
  const JointIndex wrist = *skeleton_.find("RightHand"), elbow = skeleton_.parent(wrist);
  const Expected before = expected_metrics(run.plan, run.reference_poses, run.motion, poses);
  // Frames 3, 17..20 (lanes of the first chunks) and 4997 (the partial last chunk).
  for (const long long f : {3LL, 17LL, 18LL, 19LL, 20LL, 4997LL}) {
    const auto i = static_cast<size_t>(f * n);
    run.reference_poses.positions[i + static_cast<size_t>(knee)] = run.reference_poses.positions[i + static_cast<size_t>(hip)];
    poses.positions[i + static_cast<size_t>(wrist)] = poses.positions[i + static_cast<size_t>(elbow)];
  }
  const RetargetMetrics m = measure_retarget(run.plan, run.reference_poses, run.motion, poses);
  const Expected want = expected_metrics(run.plan, run.reference_poses, run.motion, poses);
  EXPECT_NE(want.mean_dir, before.mean_dir);  // the collapse changed what is measured
  expect_matches(m, want, 4);
}

TEST_F(RetargetMetricsOnWalk, GroundOverloadAndThreadCountGiveTheSameBits) {
  test::RetargetRun run = test::run_retarget(skeleton_, clip_, skeleton_);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (Quat& q : run.motion.local_rotations) q = (q * Quat(Eigen::AngleAxisd(noise(rng), Vec3::UnitY()))).normalized();
  const Poses poses = compute_poses(skeleton_, run.motion);
  const RetargetMetrics many = measure_retarget(run.plan, run.reference_poses, run.motion, poses);
  const RetargetMetrics with_ground = measure_retarget(run.plan, run.reference_poses, run.motion, poses, run.ground);
  expect_same_bits(many, with_ground);
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  expect_same_bits(many, measure_retarget(run.plan, run.reference_poses, run.motion, poses, run.ground));
}

TEST(RetargetMetrics, MismatchedSizesGiveAllZero) {
  const Skeleton s = test::make_random_skeleton(1, 6);
  const Motion clip = test::make_random_motion(s, 2, 10);
  const test::RetargetRun run = test::run_retarget(s, clip, s);
  Poses short_poses = run.reference_poses;
  short_poses.positions.pop_back();
  short_poses.global_rotations.pop_back();
  const RetargetMetrics m = measure_retarget(run.plan, short_poses, run.motion, run.poses);
  EXPECT_EQ(m.max_bone_length_error, 0.0);
  EXPECT_EQ(m.root_height_ratio, 0.0);
  EXPECT_TRUE(m.max_direction_error_deg_per_frame.empty());
  const RetargetMetrics g = measure_retarget(run.plan, short_poses, run.motion, run.poses, run.ground);
  EXPECT_TRUE(g.max_direction_error_deg_per_frame.empty());
}

}  // namespace
}  // namespace motionmill
