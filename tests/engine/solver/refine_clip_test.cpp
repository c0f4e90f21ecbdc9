#include "engine/solver/refine_clip.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <numeric>

#include "engine/math/so3.h"
#include "engine/metrics/constraint_metrics.h"
#include "tests/common/test_util.h"

namespace motionmill {
namespace {

// Root -> chest -> two three-bone arms (hands 4 and 7), Y up.
Skeleton two_arms() {
  SkeletonDesc d;
  d.joints = {{"root", "", Vec3(0, 1, 0), {}},        {"chest", "root", Vec3(0, 0.5, 0), {}},
              {"l_arm", "chest", Vec3(0.2, 0, 0), {}}, {"l_fore", "l_arm", Vec3(0.3, 0, 0), {}},
              {"l_hand", "l_fore", Vec3(0.3, 0, 0), {}}, {"r_arm", "chest", Vec3(-0.2, 0, 0), {}},
              {"r_fore", "r_arm", Vec3(-0.3, 0, 0), {}}, {"r_hand", "r_fore", Vec3(-0.3, 0, 0), {}}};
  return std::move(build_skeleton(d)).value();
}

// Arms swing forward and back smoothly.
Motion swinging(const Skeleton& s, long long frames) {
  Motion m = make_rest_motion(s, frames, 30);
  for (long long f = 0; f < frames; ++f) {
    const double ph = 0.15 * static_cast<double>(f);
    m.root_translations[static_cast<size_t>(f)] = Vec3(0.01 * static_cast<double>(f), 1, 0);
    m.rotation(f, 1) = so3_exp(Vec3(0, 0.2 * std::sin(ph), 0));
    m.rotation(f, 2) = so3_exp(Vec3(0, -0.8 - 0.5 * std::sin(ph), 0.2));
    m.rotation(f, 3) = so3_exp(Vec3(0, -0.4, 0.1 * std::cos(ph)));
    m.rotation(f, 5) = so3_exp(Vec3(0, 0.8 + 0.5 * std::sin(ph), -0.2));
    m.rotation(f, 6) = so3_exp(Vec3(0, 0.4, 0));
  }
  return m;
}

struct Clip {
  Skeleton skeleton = two_arms();
  Motion motion = swinging(skeleton, 60);
  Poses poses = compute_poses(skeleton, motion);
  std::vector<JointIndex> identity = std::vector<JointIndex>(8);
  ClipConstraints constraints;

  explicit Clip(std::vector<Constraint> list, int blend = 5) {
    std::iota(identity.begin(), identity.end(), 0);
    ConstraintContext ctx;
    ctx.target = &skeleton;
    ctx.unconstrained_target = &poses;
    ctx.reference = &poses;
    ctx.reference_of_target = identity;
    ctx.blend_frames = blend;
    Result<ClipConstraints> cc = ClipConstraints::build(list, ctx);
    EXPECT_TRUE(cc.ok()) << cc.status().to_string();
    if (cc.ok()) constraints = std::move(cc).value();
  }
};

Constraint clap(long long first, long long last, double distance) {
  Constraint c;
  c.type = ConstraintType::kTouch;
  c.joints = {4, 7};
  c.first = first;
  c.last = last;
  c.distance = distance;
  return c;
}

bool same_bits(const Motion& a, const Motion& b, long long frame) {
  const auto ra = a.frame_rotations(frame);
  const auto rb = b.frame_rotations(frame);
  return std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(Quat)) == 0 &&
         std::memcmp(&a.root_translations[static_cast<size_t>(frame)], &b.root_translations[static_cast<size_t>(frame)],
                     sizeof(Vec3)) == 0;
}

TEST(RefineClip, HardTouchHoldsItsDistanceAndFramesOutsideRampsKeepTheTransfer) {
  Clip clip({clap(20, 30, 0.1)});
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  Motion refined = clip.motion;
  std::vector<SolveReport> reports(60);
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, 60}, refined, reports).ok());
  const Poses after = compute_poses(clip.skeleton, refined);
  for (long long f = 20; f <= 30; ++f) {
    EXPECT_NEAR((after.position(f, 4) - after.position(f, 7)).norm(), 0.1, 1e-9) << "frame " << f;
    EXPECT_TRUE(reports[static_cast<size_t>(f)].converged);
  }
  for (long long f = 0; f < 60; ++f) {
    if (f >= 15 && f <= 35) continue;
    EXPECT_FALSE(clip.constraints.active(f));
    EXPECT_TRUE(same_bits(refined, clip.motion, f)) << "frame " << f;
  }
  // Ramp frames move, but less than the span's frames.
  EXPECT_FALSE(same_bits(refined, clip.motion, 16));
  Result<ConstraintMetrics> m = measure_constraints({&clip.skeleton, &clip.constraints, &clip.motion, &refined,
                                                     &clip.poses, &after, reports});
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  std::cout << "touch: max residual " << m->max_residual << ", mean deviation " << m->mean_deviation_deg
            << " deg, jitter ratio " << m->jitter_ratio << ", mean iterations " << m->mean_iterations << "\n";
  EXPECT_LT(m->max_residual, 1e-9);
  EXPECT_EQ(m->constrained_frames, 21);
  EXPECT_EQ(m->non_converged_frames, 0);
  EXPECT_LT(m->jitter_ratio, 20.0);
}

TEST(RefineClip, SoftTouchErrorShrinksAsLambdaGrows) {
  Clip clip({clap(20, 30, 0.0)});
  double previous = INFINITY;
  for (double lambda : {0.1, 1.0, 10.0, 100.0, 1000.0}) {
    SolverOptions opt;
    opt.lambda = lambda;
    opt.tolerance = 1e-10;
    Motion refined = clip.motion;
    ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, 60}, refined, {}).ok());
    const Poses after = compute_poses(clip.skeleton, refined);
    double worst = 0;
    for (long long f = 20; f <= 30; ++f) worst = std::max(worst, (after.position(f, 4) - after.position(f, 7)).norm());
    EXPECT_LT(worst, previous) << "lambda " << lambda;
    previous = worst;
  }
}

TEST(RefineClip, IsDeterministicAcrossRunsAndRangeSplits) {
  Clip clip({clap(10, 25, 0.05), clap(40, 44, 0.0)});
  SolverOptions opt;
  Motion whole = clip.motion, again = clip.motion, split = clip.motion;
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, 60}, whole, {}).ok());
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, 60}, again, {}).ok());
  for (FrameRange r : {FrameRange{0, 13}, FrameRange{13, 29}, FrameRange{42, 18}})
    ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, r, split, {}).ok());
  for (long long f = 0; f < 60; ++f) {
    EXPECT_TRUE(same_bits(whole, again, f)) << "frame " << f;
    EXPECT_TRUE(same_bits(whole, split, f)) << "frame " << f;
  }
}

TEST(RefineClip, RejectsMismatchedInputs) {
  Clip clip({clap(20, 30, 0.1)});
  Motion shorter = swinging(clip.skeleton, 10);
  Status st = refine_clip(clip.skeleton, clip.constraints, SolverOptions{}, {0, 10}, shorter, {});
  EXPECT_NE(st.message().find("constraints built for 60 frames, motion has 10"), std::string::npos) << st.message();
  Motion m = clip.motion;
  st = refine_clip(clip.skeleton, clip.constraints, SolverOptions{}, {50, 20}, m, {});
  EXPECT_NE(st.message().find("outside the motion's 60 frames"), std::string::npos) << st.message();
  std::vector<SolveReport> reports(3);
  st = refine_clip(clip.skeleton, clip.constraints, SolverOptions{}, {0, 60}, m, reports);
  EXPECT_NE(st.message().find("out_reports: size 3"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace motionmill
