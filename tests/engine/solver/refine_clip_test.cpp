#include "engine/solver/refine_clip.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <numbers>
#include <numeric>

#include <tbb/task_arena.h>

#include "engine/math/so3.h"
#include "engine/metrics/constraint_metrics.h"
#include "engine/solver/solve_frame.h"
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
  Motion motion;
  Poses poses;
  std::vector<JointIndex> identity = std::vector<JointIndex>(8);
  ClipConstraints constraints;

  explicit Clip(std::vector<Constraint> list, int blend = 5, long long frames = 60)
      : motion(swinging(skeleton, frames)), poses(compute_poses(skeleton, motion)) {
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
  Result<ConstraintMetrics> m = measure_constraints({&clip.skeleton, &clip.constraints, &clip.poses, &after, reports});
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  std::cout << "touch: max residual " << m->max_residual << ", mean deviation " << m->mean_deviation_deg
            << " deg, jitter ratio " << m->jitter_ratio << ", mean iterations " << m->mean_iterations << "\n";
  EXPECT_LT(m->max_residual, 1e-9);
  EXPECT_EQ(m->constrained_frames, 21);
  EXPECT_EQ(m->non_converged_frames, 0);
  EXPECT_LT(m->jitter_ratio, 20.0);
  // The reports' deviations: each joint's angle between its transferred and its solved
  // rotation, in joint order; the metrics' mean is over every joint of the 21 frames.
  double sum_all = 0, max_all = 0;
  for (long long f = 0; f < 60; ++f) {
    double sum = 0, largest = 0;
    for (JointIndex j = 0; j < clip.skeleton.num_joints(); ++j) {
      const Quat& a = clip.motion.rotation(f, j);
      const Quat& b = refined.rotation(f, j);
      if (a.coeffs() == b.coeffs()) continue;
      const double deg = angle_between(a, b) * 180.0 / std::numbers::pi;
      sum += deg;
      largest = std::max(largest, deg);
    }
    EXPECT_EQ(reports[static_cast<size_t>(f)].deviation_sum_deg, sum) << "frame " << f;
    EXPECT_EQ(reports[static_cast<size_t>(f)].max_deviation_deg, largest) << "frame " << f;
    sum_all += sum;
    max_all = std::max(max_all, largest);
  }
  EXPECT_GT(max_all, 1.0);
  EXPECT_EQ(m->max_deviation_deg, max_all);
  EXPECT_NEAR(m->mean_deviation_deg, sum_all / (21.0 * clip.skeleton.num_joints()), 1e-12 * sum_all);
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

TEST(RefineClip, IsDeterministicAcrossRunsThreadCountsAndChunkAlignedSplits) {
  // Spans cross the warm-start chunk boundaries (1, 2 and 3 chunks in).
  const long long frames = 3 * kWarmStartChunk + 20;
  const long long c = kWarmStartChunk;
  Clip clip({clap(c - 14, c + 16, 0.05), clap(2 * c - 8, 2 * c + 12, 0.0), clap(3 * c - 7, 3 * c + 8, 0.02)}, 5, frames);
  SolverOptions opt;
  Motion whole = clip.motion, again = clip.motion, one_thread = clip.motion, split = clip.motion;
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, frames}, whole, {}).ok());
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, frames}, again, {}).ok());
  tbb::task_arena single(1);
  single.execute([&] {
    ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, frames}, one_thread, {}).ok());
  });
  for (FrameRange r : {FrameRange{0, c}, FrameRange{c, 2 * c}, FrameRange{3 * c, frames - 3 * c}})
    ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, r, split, {}).ok());
  for (long long f = 0; f < frames; ++f) {
    EXPECT_TRUE(same_bits(whole, again, f)) << "frame " << f;
    EXPECT_TRUE(same_bits(whole, one_thread, f)) << "frame " << f;
    EXPECT_TRUE(same_bits(whole, split, f)) << "frame " << f;
  }
}

TEST(RefineClip, WarmStartsCutIterationsAndReachTheColdSolvesObjective) {
  // Every frame solved on its own (solve_frame from its transfer) against refine_clip,
  // which starts each frame from its predecessor's correction inside a chunk.
  Clip clip({clap(10, 50, 0.0)});
  SolverOptions opt;
  Motion warm = clip.motion;
  std::vector<SolveReport> reports(60);
  ASSERT_TRUE(refine_clip(clip.skeleton, clip.constraints, opt, {0, 60}, warm, reports).ok());
  SolveWorkspace ws(clip.skeleton, clip.constraints.max_rows());
  long long cold_iterations = 0, warm_iterations = 0;
  for (long long f = 0; f < 60; ++f) {
    const auto terms = clip.constraints.terms(f);
    if (terms.empty()) continue;
    std::vector<Quat> rot(clip.motion.frame_rotations(f).begin(), clip.motion.frame_rotations(f).end());
    Vec3 root = clip.motion.root_translations[static_cast<size_t>(f)];
    SolveReport cold;
    ASSERT_TRUE(solve_frame(clip.skeleton, terms, opt, rot, root, {}, ws, cold).ok());
    cold_iterations += cold.iterations;
    warm_iterations += reports[static_cast<size_t>(f)].iterations;
    EXPECT_DOUBLE_EQ(reports[static_cast<size_t>(f)].initial_cost, cold.initial_cost) << "frame " << f;
    EXPECT_NEAR(reports[static_cast<size_t>(f)].final_cost, cold.final_cost, 1e-4 * cold.final_cost) << "frame " << f;
  }
  std::cout << "iterations: cold " << cold_iterations << ", warm " << warm_iterations << "\n";
  EXPECT_LT(warm_iterations, cold_iterations);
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
