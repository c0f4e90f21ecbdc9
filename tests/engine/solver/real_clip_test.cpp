// Real-clip tests of the constraint pipeline: reference FK -> contact detection -> transfer
// -> unconstrained target FK -> constraint targets -> refine -> final FK -> metrics.
#if __has_include("engine/retarget/transfer.h") && __has_include("io/bvh/bvh_reader.h")

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <tuple>

#include "engine/constraints/contact_detection.h"
#include "engine/math/so3.h"
#include "engine/metrics/constraint_metrics.h"
#include "engine/retarget/plan.h"
#include "engine/retarget/target_scale.h"
#include "engine/retarget/transfer.h"
#include "engine/skeleton/measure.h"
#include "engine/solver/refine_clip.h"
#include "engine/solver/solve_frame.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/rig_file.h"
#include "tests/common/retargeted_clip.h"
#include "tests/common/test_util.h"
#include "tests/engine/solver/solver_test_util.h"

namespace motionmill {
namespace {

using fixture::RetargetedClip;

bool same_frame_bits(const Motion& a, const Motion& b, long long f) {
  const auto ra = a.frame_rotations(f), rb = b.frame_rotations(f);
  return std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(Quat)) == 0;
}

class ClapClip : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    clip_ = new RetargetedClip();
    ScaleSpec arms;
    arms.entries = {{"arms", 1.3}};
    loaded_ = clip_->load("meta27_walk_clap.bvh", "meta27.toml", arms);
    if (!loaded_) ADD_FAILURE() << clip_->error;
  }
  static void TearDownTestSuite() { delete clip_; }
  static RetargetedClip* clip_;
  static bool loaded_;
};
RetargetedClip* ClapClip::clip_ = nullptr;
bool ClapClip::loaded_ = false;

TEST_F(ClapClip, DetectedClapsHoldTheReferenceHandDistanceInHardMode) {
  ASSERT_TRUE(loaded_);
  const RetargetedClip& c = *clip_;
  const JointIndex lh = c.joint("LeftHand"), rh = c.joint("RightHand");
  ASSERT_NE(lh, kNoParent);
  ContactDetectionOptions opt;
  opt.feet = false;
  opt.pairs = {{lh, rh}};
  const std::vector<Constraint> claps = detect_contacts(c.data.skeleton, c.reference_poses, c.data.motion.fps,
                                                        c.plan.mapping.reference_of_target, c.target, {}, opt);
  for (const Constraint& k : claps) std::cout << "clap frames [" << k.first << ", " << k.last << "]\n";
  ASSERT_EQ(claps.size(), 4u);
  const long long expected[4] = {317, 470, 645, 812};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_LE(claps[i].first, expected[i]);
    EXPECT_GE(claps[i].last, expected[i]);
  }
  Result<ClipConstraints> cc = ClipConstraints::build(claps, c.context());
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  SolverOptions hard;
  hard.mode = SolverOptions::Mode::kHard;
  Motion refined = c.transfer;
  std::vector<SolveReport> reports(static_cast<size_t>(refined.num_frames()));
  ASSERT_TRUE(refine_clip(c.target, *cc, hard, {0, refined.num_frames()}, refined, reports).ok());
  const Poses after = compute_poses(c.target, refined);
  const JointIndex rl = c.plan.mapping.reference_of_target[static_cast<size_t>(lh)];
  const JointIndex rr = c.plan.mapping.reference_of_target[static_cast<size_t>(rh)];
  double worst = 0, worst_before = 0;
  for (const Constraint& k : claps) {
    for (long long f = k.first; f <= k.last; ++f) {
      const double d_ref = (c.reference_poses.position(f, rl) - c.reference_poses.position(f, rr)).norm();
      worst = std::max(worst, std::abs((after.position(f, lh) - after.position(f, rh)).norm() - d_ref));
      worst_before = std::max(
          worst_before, std::abs((c.unconstrained.position(f, lh) - c.unconstrained.position(f, rh)).norm() - d_ref));
    }
  }
  std::cout << "hand distance error: transfer " << worst_before << ", hard solve " << worst << " (height "
            << c.height << ")\n";
  EXPECT_LE(worst, 0.005 * c.height);
  EXPECT_GT(worst_before, 0.005 * c.height) << "arms x1.3 should break the clap without the solve";
  for (long long f = 0; f < refined.num_frames(); ++f) {
    if (!cc->active(f)) {
      EXPECT_TRUE(same_frame_bits(refined, c.transfer, f)) << "frame " << f;
    }
  }
  Result<ConstraintMetrics> m = measure_constraints(
      {&c.target, &cc.value(), &c.unconstrained, &after, reports});
  ASSERT_TRUE(m.ok());
  std::cout << "clap metrics: max residual " << m->max_residual << ", deviation mean " << m->mean_deviation_deg
            << " max " << m->max_deviation_deg << " deg, jitter " << m->jitter_ratio << ", iterations mean "
            << m->mean_iterations << " max " << m->max_iterations << ", non-converged " << m->non_converged_frames
            << " of " << m->constrained_frames << "\n";
  EXPECT_EQ(m->non_converged_frames, 0);
}

TEST_F(ClapClip, SoftModeErrorShrinksAsLambdaGrows) {
  ASSERT_TRUE(loaded_);
  const RetargetedClip& c = *clip_;
  Constraint touch;
  touch.type = ConstraintType::kTouch;
  touch.joints = {c.joint("LeftHand"), c.joint("RightHand")};
  touch.first = 312;
  touch.last = 324;
  touch.weight = 1;
  Result<ClipConstraints> cc = ClipConstraints::build({touch}, c.context());
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  double previous = INFINITY;
  for (double lambda : {1e-3, 1e-2, 1e-1, 1.0, 10.0}) {
    SolverOptions soft;
    soft.lambda = lambda;
    soft.tolerance = 1e-10;
    Motion refined = c.transfer;
    ASSERT_TRUE(refine_clip(c.target, *cc, soft, {0, refined.num_frames()}, refined, {}).ok());
    const Poses after = compute_poses(c.target, refined);
    double worst = 0;
    for (long long f = 312; f <= 324; ++f)
      for (const FrameTerm& t : cc->terms(f)) worst = std::max(worst, (after.position(f, t.joint) - t.target).norm());
    std::cout << "lambda " << lambda << ": max residual " << worst << "\n";
    EXPECT_LT(worst, previous);
    previous = worst;
  }
}

TEST_F(ClapClip, SeedFormulationGradientDescentReachesTheLevenbergMarquardtOptimum) {
  ASSERT_TRUE(loaded_);
  const RetargetedClip& c = *clip_;
  for (bool reference_distance : {false, true}) {
    Constraint touch;
    touch.type = ConstraintType::kTouch;
    touch.joints = {c.joint("LeftHand"), c.joint("RightHand")};
    touch.first = 468;
    touch.last = 472;
    touch.meet_at_reference = true;
    if (!reference_distance) touch.distance = 0.0;
    touch.weight = 1;
    ConstraintContext ctx = c.context();
    ctx.blend_frames = 0;
    ctx.blend_seconds = 0;
    Result<ClipConstraints> cc = ClipConstraints::build({touch}, ctx);
    ASSERT_TRUE(cc.ok()) << cc.status().to_string();
    SolverOptions lm;
    lm.lambda = 0.05;
    lm.tolerance = 1e-13;
    SolverOptions gd = lm;
    gd.method = SolverOptions::Method::kGradientDescent;
    gd.max_iterations = 200000;
    SolveWorkspace ws(c.target, cc->max_rows());
    for (long long f = 468; f <= 472; f += 2) {
      std::vector<Quat> rot_lm(c.transfer.frame_rotations(f).begin(), c.transfer.frame_rotations(f).end());
      std::vector<Quat> rot_gd = rot_lm;
      Vec3 t_lm = c.transfer.root_translations[static_cast<size_t>(f)], t_gd = t_lm;
      SolveReport r_lm, r_gd;
      ASSERT_TRUE(solve_frame(c.target, cc->terms(f), lm, rot_lm, t_lm, c.transfer.frame_translations(f), ws, r_lm).ok());
      ASSERT_TRUE(solve_frame(c.target, cc->terms(f), gd, rot_gd, t_gd, c.transfer.frame_translations(f), ws, r_gd).ok());
      std::cout << "seed clap frame " << f << (reference_distance ? " (reference distance)" : " (distance 0)")
                << ": E0 " << r_lm.initial_cost << ", LM " << r_lm.final_cost << " in " << r_lm.iterations
                << " iterations, GD " << r_gd.final_cost << " in " << r_gd.iterations << " iterations\n";
      EXPECT_NEAR(r_gd.final_cost, r_lm.final_cost, 1e-4 * r_lm.initial_cost);
      EXPECT_LT(10 * r_lm.iterations, r_gd.iterations);
    }
  }
}

class WalkFeet : public ::testing::TestWithParam<double> {};

// Issue 5 acceptance: CMU 12_01 (120 fps walk) onto legs x0.8 and x1.2, automatic contacts,
// hard mode. Planted-joint drift down >= 90% vs the transfer, no floor penetration beyond
// 0.2% of the height, jitter (max joint acceleration, refined / transfer) <= 1.5.
TEST_P(WalkFeet, PlantsRemoveSkatingWithoutPenetrationOrJitter) {
  RetargetedClip c;
  ScaleSpec legs;
  legs.entries = {{"legs", GetParam()}};
  ASSERT_TRUE(c.load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", legs)) << c.error;
  std::vector<JointIndex> feet;
  for (const char* key : {"LeftFoot", "LeftToes", "RightFoot", "RightToes"}) {
    const JointIndex j = c.joint(key);
    ASSERT_NE(j, kNoParent) << key;
    feet.push_back(j);
  }
  const std::vector<Constraint> contacts =
      detect_contacts(c.data.skeleton, c.reference_poses, c.data.motion.fps, c.plan.mapping.reference_of_target,
                      c.target, feet, ContactDetectionOptions{});
  int plants = 0;
  for (const Constraint& k : contacts) plants += k.type == ConstraintType::kPlant ? 1 : 0;
  Result<ClipConstraints> cc = ClipConstraints::build(contacts, c.context());
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  SolverOptions hard;
  hard.mode = SolverOptions::Mode::kHard;
  Motion refined = c.transfer;
  std::vector<SolveReport> reports(static_cast<size_t>(refined.num_frames()));
  ASSERT_TRUE(refine_clip(c.target, *cc, hard, {0, refined.num_frames()}, refined, reports).ok());
  const Poses after = compute_poses(c.target, refined);
  Result<ConstraintMetrics> m = measure_constraints(
      {&c.target, &cc.value(), &c.unconstrained, &after, reports});
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  std::cout << "legs x" << GetParam() << ": " << plants << " plants, skate " << m->foot_skate_before << " -> "
            << m->foot_skate_after << ", penetration " << m->max_floor_penetration << " (height " << c.height
            << "), jitter " << m->jitter_ratio << ", max residual " << m->max_residual << ", iterations mean "
            << m->mean_iterations << ", non-converged " << m->non_converged_frames << "/" << m->constrained_frames
            << "\n";
  for (const auto& [type, value] : m->max_residual_by_type) std::cout << "  " << type << " max residual " << value << "\n";
  for (long long f = 0; f < refined.num_frames(); f += 50) {
    const SolveReport& r = reports[static_cast<size_t>(f)];
    std::cout << "  frame " << f << ": terms " << cc->terms(f).size() << ", it " << r.iterations << ", res "
              << r.max_residual << ", E " << r.initial_cost << " -> " << r.final_cost << "\n";
  }
  // Frame 0 of this file is a rest-pose frame (a capture glitch: every joint jumps between
  // frames 0 and 1), so the clip-wide jitter ratio above compares against that jump and
  // would hide anything smaller. The same ratio over the walk itself (accelerations at
  // frames 2 .. F-2, which do not touch frame 0) is the strict check.
  double walk_jitter = 0;
  for (JointIndex j : feet) {
    double before = 0, after_max = 0;
    for (long long f = 2; f + 1 < refined.num_frames(); ++f) {
      auto acc = [&](const Poses& p) {
        return (p.position(f + 1, j) - 2.0 * p.position(f, j) + p.position(f - 1, j)).norm();
      };
      before = std::max(before, acc(c.unconstrained));
      after_max = std::max(after_max, acc(after));
    }
    walk_jitter = std::max(walk_jitter, after_max / before);
  }
  std::cout << "  jitter over frames 2..F-2 (without the rest-pose frame 0): " << walk_jitter << "\n";
  EXPECT_LE(walk_jitter, 1.5);
  EXPECT_GE(plants, 6);
  // Measured: 1.2e-5 / 1.7e-5 after 0.0121 / 0.0165 (9.2e-5 / 1.5e-4 before the feet were
  // fitted into the leg's reach: the hard solve could not hold a heel-off toe); the walk
  // jitter below 1.18 / 1.06 (1.18 / 1.36 before).
  EXPECT_LE(m->foot_skate_after, 0.002 * m->foot_skate_before);
  EXPECT_LE(m->max_floor_penetration, 0.002 * c.height);
  EXPECT_LE(m->jitter_ratio, 1.5);
}

INSTANTIATE_TEST_SUITE_P(Legs, WalkFeet, ::testing::Values(0.8, 1.2));

// The CMU walk onto its own body: the transfer is the reference itself, so foot contacts
// have almost nothing to fix and must leave the legs as they are. Before detected plants
// lost the frames where the reference's foot leaves (trim_detected_plants), the ankle's
// plant ran through heel off, its anchor was lifted into reach of the straight leg at the
// span's end, and the knee bent through every stance: the median frame's largest joint
// change was 22 degrees (2.5 with the trim, soft mode), with the plants met either way.
TEST(WalkFeetOnItsOwnBody, ContactsLeaveTheStanceLegsAlmostUnchanged) {
  RetargetedClip c;
  ScaleSpec same;
  same.entries = {{"legs", 1.0}};
  ASSERT_TRUE(c.load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", same)) << c.error;
  std::vector<JointIndex> feet;
  for (const char* key : {"LeftFoot", "LeftToes", "RightFoot", "RightToes"}) feet.push_back(c.joint(key));
  const std::vector<Constraint> contacts =
      detect_contacts(c.data.skeleton, c.reference_poses, c.data.motion.fps, c.plan.mapping.reference_of_target,
                      c.target, feet, ContactDetectionOptions{});
  Result<ClipConstraints> cc = ClipConstraints::build(contacts, c.context());
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  Motion refined = c.transfer;
  std::vector<SolveReport> reports(static_cast<size_t>(refined.num_frames()));
  ASSERT_TRUE(refine_clip(c.target, *cc, SolverOptions{}, {0, refined.num_frames()}, refined, reports).ok());
  std::vector<double> largest_change;
  for (long long f = 0; f < refined.num_frames(); ++f) {
    double worst = 0;
    for (JointIndex j = 0; j < c.target.num_joints(); ++j)
      worst = std::max(worst, angle_between(c.transfer.rotation(f, j), refined.rotation(f, j)));
    largest_change.push_back(worst * 180.0 / std::numbers::pi);
  }
  std::nth_element(largest_change.begin(), largest_change.begin() + static_cast<long>(largest_change.size() / 2),
                   largest_change.end());
  const double median = largest_change[largest_change.size() / 2];
  const Poses after = compute_poses(c.target, refined);
  Result<ConstraintMetrics> m = measure_constraints(
      {&c.target, &cc.value(), &c.unconstrained, &after, reports});
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  std::cout << "own body: median frame's largest joint change " << median << " degrees, skate "
            << m->foot_skate_before << " -> " << m->foot_skate_after << ", max residual " << m->max_residual << "\n";
  EXPECT_LE(median, 5.0);
  EXPECT_LE(m->foot_skate_after, 0.01 * m->foot_skate_before);
  EXPECT_LE(m->max_residual, 1e-4 * c.height);
}

// Issue 7: the CMU walk with every detected contact (plants and floors), soft and hard mode,
// legs x0.8 and x1.2. Without the limb start, ~1 frame in 6 (legs near full stretch) ran
// 20-100 Gauss-Newton iterations (linear convergence). Prints the histogram (frames per
// iteration count) that the issue asks for.
struct WalkContacts {
  RetargetedClip clip;
  std::unique_ptr<ClipConstraints> constraints;

  bool load(double legs) {
    ScaleSpec scale;
    scale.entries = {{"legs", legs}};
    if (!clip.load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", scale)) {
      ADD_FAILURE() << clip.error;
      return false;
    }
    std::vector<JointIndex> feet;
    for (const char* key : {"LeftFoot", "LeftToes", "RightFoot", "RightToes"}) feet.push_back(clip.joint(key));
    const std::vector<Constraint> contacts =
        detect_contacts(clip.data.skeleton, clip.reference_poses, clip.data.motion.fps,
                        clip.plan.mapping.reference_of_target, clip.target, feet, ContactDetectionOptions{});
    Result<ClipConstraints> cc = ClipConstraints::build(contacts, clip.context());
    if (!cc.ok()) {
      ADD_FAILURE() << cc.status().to_string();
      return false;
    }
    constraints = std::make_unique<ClipConstraints>(std::move(cc).value());
    return true;
  }
};

class WalkContactsConvergence : public ::testing::TestWithParam<std::tuple<double, bool>> {};

TEST_P(WalkContactsConvergence, EveryConstrainedFrameConvergesInAFewIterations) {
  const auto [legs, hard] = GetParam();
  WalkContacts w;
  ASSERT_TRUE(w.load(legs));
  SolverOptions opt;
  if (hard) opt.mode = SolverOptions::Mode::kHard;
  Motion refined = w.clip.transfer;
  std::vector<SolveReport> reports(static_cast<size_t>(refined.num_frames()));
  ASSERT_TRUE(refine_clip(w.clip.target, *w.constraints, opt, {0, refined.num_frames()}, refined, reports).ok());
  std::map<int, int> histogram;
  long long solved = 0, non_converged = 0, total = 0, worst_frame = -1;
  int worst = 0;
  for (long long f = 0; f < refined.num_frames(); ++f) {
    if (!w.constraints->active(f)) continue;
    const SolveReport& r = reports[static_cast<size_t>(f)];
    if (r.iterations == 0) continue;  // every term satisfied at the transfer
    ++histogram[r.iterations];
    ++solved;
    total += r.iterations;
    if (!r.converged) ++non_converged;
    if (r.iterations > worst) {
      worst = r.iterations;
      worst_frame = f;
    }
  }
  std::cout << "legs x" << legs << (hard ? " hard" : " soft") << ": " << solved << " solved frames, mean "
            << static_cast<double>(total) / static_cast<double>(std::max<long long>(solved, 1))
            << " iterations, max " << worst << " (frame " << worst_frame << "), non-converged " << non_converged
            << "\n  histogram (iterations: frames):";
  for (const auto& [it, n] : histogram) std::cout << " " << it << ":" << n;
  std::cout << "\n";
  ASSERT_GT(solved, 100);
  // These bounds pin the state measured with the limb start (limb_start.h; its Newton
  // steps count as iterations) and the feet fitted into reach (clip_constraints.cpp):
  // 0 / 0 frames non-converged and a mean of 3.04 / 2.99 iterations on legs x0.8 / x1.2,
  // soft and hard alike (without the limb start, soft: 11.9 / 11.8 with 7 / 6 frames at
  // max_iterations; without the fit, hard: 7.8 / 9.2 with 32 / 43 frames non-converged,
  // every one a heel-off ankle beyond the leg's length). So that it cannot get worse
  // unnoticed.
  const double mean = static_cast<double>(total) / static_cast<double>(solved);
  EXPECT_LE(non_converged, 1) << (hard ? "hard" : "soft");
  EXPECT_LE(mean, 3.4) << (hard ? "hard" : "soft");
}

INSTANTIATE_TEST_SUITE_P(LegsAndMode, WalkContactsConvergence,
                         ::testing::Combine(::testing::Values(0.8, 1.2), ::testing::Values(false, true)));

// The frame the issue measured (legs x1.2, frame 13, soft mode; plants on LeftFoot and
// LeftToeBase, floors on both feet), the leg near full stretch. Plain Gauss-Newton from
// the transfer creeps to its 100-iteration limit and stops higher (E 0.47369); the limb
// start (limb_start.h) reaches E 0.47324 in a few Newton steps, and the plain solver started
// there and run to a far tighter tolerance finds nothing lower. (Before detected plants
// were trimmed where the reference's foot leaves, this frame's ankle anchor was lifted into
// the straight leg's reach: E 1.17054 against plain's 1.1801 in 28 iterations; before the
// root's travel followed the thigh and shin (x1.2 here, not the pelvis heights' 1.17),
// E 0.40440 against plain's 0.40506.)
TEST(WalkContactsFrame13, SoftPlantConvergesInAFewIterations) {
  WalkContacts w;
  ASSERT_TRUE(w.load(1.2));
  const long long f = 13;
  const std::span<const FrameTerm> terms = w.constraints->terms(f);
  for (const FrameTerm& t : terms)
    std::cout << "  term " << (t.kind == TermKind::kPoint ? "point" : "above") << " joint "
              << w.clip.target.joint_name(t.joint) << " weight " << t.weight << "\n";
  SolveWorkspace ws(w.clip.target, w.constraints->max_rows());
  auto solve = [&](const SolverOptions& opt, SolveReport& out_report, std::span<const Quat> start = {}) {
    std::vector<Quat> rot(w.clip.transfer.frame_rotations(f).begin(), w.clip.transfer.frame_rotations(f).end());
    Vec3 root = w.clip.transfer.root_translations[static_cast<size_t>(f)];
    EXPECT_TRUE(solve_frame(w.clip.target, terms, opt, rot, root, w.clip.transfer.frame_translations(f), ws,
                            out_report, start)
                    .ok());
    return rot;
  };
  SolveReport r, plain, polished, towards_toes;
  // The limb's plain minimum (step 2b of limb_start.h off; it is checked below).
  SolverOptions minimum;
  minimum.knee_towards_toes = false;
  const std::vector<Quat> result = solve(minimum, r);
  SolverOptions no_limb = minimum;
  no_limb.limb_start = false;
  solve(no_limb, plain);
  SolverOptions strict = no_limb;
  strict.tolerance = 1e-15;
  strict.max_iterations = 2000;
  const std::vector<Quat> tight = solve(strict, polished, result);
  double moved = 0;
  for (size_t k = 0; k < result.size(); ++k) moved = std::max(moved, angle_between(result[k], tight[k]));
  std::cout << "frame 13: E0 " << r.initial_cost << ", E " << r.final_cost << " in " << r.iterations
            << " iterations (converged " << r.converged << "); plain LM " << plain.final_cost << " in "
            << plain.iterations << "; polished to 1e-15: E " << polished.final_cost << " in " << polished.iterations
            << " iterations, joints moved <= " << moved * 180 / std::numbers::pi << " deg\n";
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.iterations, 10);
  EXPECT_LE(r.final_cost, 0.4735);
  EXPECT_LT(r.final_cost, plain.final_cost - 3e-4);
  EXPECT_GE(plain.iterations, 30);
  EXPECT_LE(r.final_cost - polished.final_cost, 1e-8 * polished.final_cost);
  // Radians. The polish creeps along the flat swivel (1.1e-6 here, 6e-5 degrees); another
  // minimum would be degrees away.
  EXPECT_LT(moved, 1e-5);

  // By default (2b) the straight leg's knee bends towards the toes instead: that minimum
  // has it 43 degrees round to the side. The same few Newton steps; the prior pays for it
  // (E 0.637 against 0.473), the plants are met as well.
  const std::vector<Quat> toes_result = solve(SolverOptions{}, towards_toes);
  std::cout << "towards the toes: E " << towards_toes.final_cost << " in " << towards_toes.iterations
            << " iterations, max residual " << towards_toes.max_residual << "\n";
  EXPECT_TRUE(towards_toes.converged);
  EXPECT_LE(towards_toes.iterations, 10);
  EXPECT_LE(towards_toes.max_residual, r.max_residual * 1.5 + 1e-9);
  EXPECT_LT(towards_toes.final_cost, 0.7);
  const Skeleton& body = w.clip.target;
  const JointIndex hip = *body.find("LeftUpLeg"), knee = *body.find("LeftLeg"), ankle = *body.find("LeftFoot"),
                   toe = *body.find("LeftToeBase");
  const auto side_of_knee = [&](const std::vector<Quat>& rot) {  // off the hip -> ankle line, and the toes
    const std::vector<Vec3> p =
        test::positions_of(body, rot, w.clip.transfer.root_translations[static_cast<size_t>(f)]);
    const Vec3 line = (p[static_cast<size_t>(ankle)] - p[static_cast<size_t>(hip)]).normalized();
    const auto off = [&](const Vec3& v) { return Vec3(v - v.dot(line) * line).normalized(); };
    return std::pair{off(p[static_cast<size_t>(knee)] - p[static_cast<size_t>(hip)]),
                     off(p[static_cast<size_t>(toe)] - p[static_cast<size_t>(ankle)])};
  };
  const auto [toes_knee, toes] = side_of_knee(toes_result);
  const auto [minimum_knee, minimum_toes] = side_of_knee(result);
  EXPECT_GT(toes_knee.dot(toes), 0.95) << "the knee towards the toes";
  EXPECT_LT(minimum_knee.dot(minimum_toes), 0.9) << "the plain minimum's knee is round to the side";
}

}  // namespace
}  // namespace motionmill

#endif
