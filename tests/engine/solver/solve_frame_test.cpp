// GCC 12 false positive in its AVX-512 headers with Eigen dynamic vectors (GCC PR 105593).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "engine/solver/solve_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "tests/common/test_util.h"
#include "tests/engine/solver/solver_test_util.h"

namespace motionmill {
namespace {

using test::above_term;
using test::make_chain;
using test::point_term;
using test::positions_of;

// Residuals of `terms` for a perturbed pose (L_k <- L_k exp(d) or root + d).
Eigen::VectorXd residuals_at(const Skeleton& s, std::span<const FrameTerm> terms, std::vector<Quat> rot, Vec3 root,
                             int column, double h) {
  const int nj = s.num_joints();
  Vec3 d = Vec3::Zero();
  d[column % 3] = h;
  if (column < 3 * nj) {
    rot[static_cast<size_t>(column / 3)] = rot[static_cast<size_t>(column / 3)] * so3_exp(d);
  } else {
    root += d;
  }
  std::vector<Quat> g(static_cast<size_t>(nj));
  std::vector<Vec3> p(static_cast<size_t>(nj));
  forward_kinematics_frame(s, rot, root, {}, g, p);
  const int rows = count_rows(terms);
  Eigen::VectorXd e(rows);
  Eigen::MatrixXd jac(rows, 3 * nj + 3);
  constraint_jacobian(s, terms, g, p, e, jac);
  return e;
}

TEST(SolveFrame, JacobianMatchesCentralDifferencesOnRandomSkeletons) {
  for (std::uint64_t seed : {3u, 17u, 92u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Skeleton s = test::make_random_skeleton(seed, 14);
    const Motion m = test::make_random_motion(s, seed + 1, 1);
    const int nj = s.num_joints();
    std::vector<Quat> rot(m.local_rotations.begin(), m.local_rotations.end());
    const Vec3 root = m.root_translations[0];
    const std::vector<Vec3> p = positions_of(s, rot, root);
    std::mt19937_64 rng(seed);
    std::vector<FrameTerm> terms;
    for (JointIndex j : {nj - 1, nj / 2, nj - 3})
      terms.push_back(point_term(j, p[static_cast<size_t>(j)] + test::random_vec(rng, 0.3)));
    // An active one-sided term (level above the joint), away from its kink.
    const Vec3 n = test::random_vec(rng, 1.0).normalized();
    terms.push_back(above_term(nj - 2, n, n.dot(p[static_cast<size_t>(nj - 2)]) + 0.2));
    const int rows = count_rows(terms);
    std::vector<Quat> g(static_cast<size_t>(nj));
    std::vector<Vec3> pos(static_cast<size_t>(nj));
    forward_kinematics_frame(s, rot, root, {}, g, pos);
    Eigen::VectorXd e(rows);
    Eigen::MatrixXd jac(rows, 3 * nj + 3);
    constraint_jacobian(s, terms, g, pos, e, jac);
    const double h = 1e-6;
    double worst = 0;
    for (int c = 0; c < 3 * nj + 3; ++c) {
      const Eigen::VectorXd fd =
          (residuals_at(s, terms, rot, root, c, h) - residuals_at(s, terms, rot, root, c, -h)) / (2 * h);
      const double scale = std::max(1.0, jac.col(c).norm());
      worst = std::max(worst, (fd - jac.col(c)).norm() / scale);
    }
    EXPECT_LE(worst, 1e-6);
    // The above term is active: its residual is level - n.x > 0.
    EXPECT_NEAR(e[rows - 1], 0.2, 1e-12);
  }
}

// Jacobian of `terms` at a perturbed pose (column `column` moved by h), for the Hessian check.
Eigen::MatrixXd jacobian_at(const Skeleton& s, std::span<const FrameTerm> terms, std::vector<Quat> rot, Vec3 root,
                            int column, double h) {
  const int nj = s.num_joints();
  Vec3 d = Vec3::Zero();
  d[column % 3] = h;
  if (column < 3 * nj) {
    rot[static_cast<size_t>(column / 3)] = rot[static_cast<size_t>(column / 3)] * so3_exp(d);
  } else {
    root += d;
  }
  std::vector<Quat> g(static_cast<size_t>(nj));
  std::vector<Vec3> p(static_cast<size_t>(nj));
  forward_kinematics_frame(s, rot, root, {}, g, p);
  const int rows = count_rows(terms);
  Eigen::VectorXd e(rows);
  Eigen::MatrixXd jac(rows, 3 * nj + 3);
  constraint_jacobian(s, terms, g, p, e, jac);
  return jac;
}

// Issue 7: the second derivatives of a world point (G_m^T [u]_x [d_k]_x G_k blocks) against
// central differences of the analytic Jacobian, and against second differences of u . x
// itself, on random trees (several branches, so non-ancestor pairs must come out zero).
TEST(SolveFrame, PointHessianMatchesFiniteDifferencesOnRandomSkeletons) {
  for (std::uint64_t seed : {5u, 23u, 71u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Skeleton s = test::make_random_skeleton(seed, 12);
    const Motion m = test::make_random_motion(s, seed + 7, 1);
    const int nj = s.num_joints();
    const int nv = 3 * nj + 3;
    std::vector<Quat> rot(m.local_rotations.begin(), m.local_rotations.end());
    const Vec3 root = m.root_translations[0];
    std::vector<Quat> g(static_cast<size_t>(nj));
    std::vector<Vec3> pos(static_cast<size_t>(nj));
    forward_kinematics_frame(s, rot, root, {}, g, pos);
    std::mt19937_64 rng(seed);
    const Vec3 u = test::random_vec(rng, 2.0);
    for (JointIndex joint : {nj - 1, nj / 2}) {
      SCOPED_TRACE("joint " + std::to_string(joint));
      Eigen::MatrixXd hess(nv, nv);
      point_hessian(s, joint, u, g, pos, hess);
      EXPECT_LE((hess - hess.transpose()).norm(), 1e-12 * std::max(1.0, hess.norm()));
      EXPECT_GT(hess.norm(), 1e-3);  // the check below must not pass on a zero matrix
      const FrameTerm term = point_term(joint, Vec3::Zero());
      const std::span<const FrameTerm> one(&term, 1);
      const double h = 1e-5;
      // Column c of d/d delta_c (u^T J). Within one joint's block this is not symmetric
      // (exp(a) exp(b) != exp(a + b) to second order): the Hessian of u . x(L exp(delta))
      // is its symmetric part. Across joints it is symmetric already.
      Eigen::MatrixXd fd(nv, nv);
      for (int c = 0; c < nv; ++c)
        fd.col(c) = (jacobian_at(s, one, rot, root, c, h) - jacobian_at(s, one, rot, root, c, -h)).transpose() * u /
                    (2 * h);
      const Eigen::MatrixXd fd_sym = 0.5 * (fd + fd.transpose());
      double worst = 0;
      for (int c = 0; c < nv; ++c)
        worst = std::max(worst, (fd_sym.col(c) - hess.col(c)).norm() / std::max(1.0, hess.col(c).norm()));
      EXPECT_LE(worst, 1e-6);
      // Joints that are not strict ancestors of `joint`, and the root translation, have
      // zero rows.
      std::vector<bool> ancestor(static_cast<size_t>(nj), false);
      for (JointIndex k = s.parent(joint); k != kNoParent; k = s.parent(k)) ancestor[static_cast<size_t>(k)] = true;
      for (int k = 0; k < nj; ++k)
        if (!ancestor[static_cast<size_t>(k)]) {
          EXPECT_EQ(hess.middleRows(3 * k, 3).norm(), 0.0) << "joint " << k;
        }
      EXPECT_EQ(hess.bottomRows(3).norm(), 0.0);
      // Entries straight from second differences of u . x(L exp(delta)) (no Jacobian
      // involved): every pair of columns of the joint's parent and grandparent.
      auto value_at = [&](int c1, double h1, int c2, double h2) {
        std::vector<Vec3> delta(static_cast<size_t>(nj), Vec3::Zero());
        delta[static_cast<size_t>(c1 / 3)][c1 % 3] += h1;
        delta[static_cast<size_t>(c2 / 3)][c2 % 3] += h2;
        std::vector<Quat> r = rot;
        for (size_t k = 0; k < r.size(); ++k) r[k] = r[k] * so3_exp(delta[k]);
        return u.dot(positions_of(s, r, root)[static_cast<size_t>(joint)]);
      };
      const double h2 = 1e-4;
      std::vector<int> cols;
      JointIndex k = s.parent(joint);
      for (int n = 0; n < 2 && k != kNoParent; ++n, k = s.parent(k))
        for (int i = 0; i < 3; ++i) cols.push_back(3 * k + i);
      ASSERT_FALSE(cols.empty());
      for (int c1 : cols) {
        for (int c2 : cols) {
          const double second = (value_at(c1, h2, c2, h2) - value_at(c1, h2, c2, -h2) -
                                 value_at(c1, -h2, c2, h2) + value_at(c1, -h2, c2, -h2)) /
                                (4 * h2 * h2);
          EXPECT_NEAR(second, hess(c1, c2), 1e-5 * std::max(1.0, std::abs(hess(c1, c2))))
              << "columns " << c1 << ", " << c2;
        }
      }
    }
  }
}

struct ArmFrame {
  Skeleton arm = make_chain({1.0, 1.0});
  std::vector<Quat> rot = {Quat::Identity(), so3_exp(Vec3(0, 0, 0.3)), Quat::Identity()};
  Vec3 root = Vec3::Zero();
};

SolveReport solve(const ArmFrame& in, std::vector<FrameTerm> terms, const SolverOptions& opt,
                  std::vector<Quat>* out_rot = nullptr) {
  std::vector<Quat> rot = in.rot;
  Vec3 root = in.root;
  SolveWorkspace ws(in.arm, count_rows(terms));
  SolveReport report;
  EXPECT_TRUE(solve_frame(in.arm, terms, opt, rot, root, {}, ws, report).ok());
  if (out_rot != nullptr) *out_rot = rot;
  return report;
}

TEST(SolveFrame, HardModeReachesAReachablePin) {
  ArmFrame f;
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  std::vector<Quat> rot;
  const Vec3 goal(0.6, 1.2, 0.3);  // |goal| = 1.37 < 2: reachable
  const SolveReport r = solve(f, {point_term(2, goal)}, opt, &rot);
  const std::vector<Vec3> p = positions_of(f.arm, rot, f.root);
  EXPECT_LT((p[2] - goal).norm(), 1e-9);
  EXPECT_LT(r.max_residual, 1e-9);
  EXPECT_TRUE(r.converged);
  // Bones stay rigid (rotations stay rotations).
  EXPECT_NEAR((p[1] - p[0]).norm(), 1.0, 1e-12);
  EXPECT_NEAR((p[2] - p[1]).norm(), 1.0, 1e-12);
  for (const Quat& q : rot) EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

TEST(SolveFrame, ChainRootLimitsWhichJointsMove) {
  // j0 - j1 - j2 - j3 along +x, unit bones; the tip must reach a point the last two bones
  // can reach. With chain_root = j1 only j1 and j2 turn: j0 keeps its bits.
  const Skeleton chain = make_chain({1.0, 1.0, 1.0});
  std::vector<Quat> rot(4, Quat::Identity());
  Vec3 root = Vec3::Zero();
  const Vec3 goal(1.0 + std::sqrt(2.0), std::sqrt(2.0) - 1.0, 0.5);  // |goal - x_j1| = 1.5 < 2
  FrameTerm term = point_term(3, goal);
  term.chain_root = 1;
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  SolveWorkspace ws(chain, 3);
  SolveReport report;
  ASSERT_TRUE(solve_frame(chain, std::span<const FrameTerm>(&term, 1), opt, rot, root, {}, ws, report).ok());
  EXPECT_TRUE(report.converged);
  EXPECT_LT(report.max_residual, 1e-9);
  EXPECT_EQ(rot[0].coeffs(), Quat::Identity().coeffs());
  EXPECT_EQ(rot[3].coeffs(), Quat::Identity().coeffs());  // the tip's own rotation never moves it
  EXPECT_GT(angle_between(rot[1], Quat::Identity()), 1e-3);
  const std::vector<Vec3> p = positions_of(chain, rot, root);
  EXPECT_LT((p[3] - goal).norm(), 1e-9);
  // Without a chain root the base turns too (the prior spreads the rotation).
  term.chain_root = kNoParent;
  std::vector<Quat> all(4, Quat::Identity());
  ASSERT_TRUE(solve_frame(chain, std::span<const FrameTerm>(&term, 1), opt, all, root, {}, ws, report).ok());
  EXPECT_GT(angle_between(all[0], Quat::Identity()), 1e-3);
  // Out of range is rejected.
  term.chain_root = 7;
  EXPECT_FALSE(solve_frame(chain, std::span<const FrameTerm>(&term, 1), opt, all, root, {}, ws, report).ok());
}

// Root with two three-bone legs (joints 1-3 and 4-6), Y up.
Skeleton two_legs() {
  SkeletonDesc d;
  d.joints = {{"hips", "", Vec3(0, 1, 0), {}},          {"l_up", "hips", Vec3(0.1, 0, 0), {}},
              {"l_low", "l_up", Vec3(0, -0.45, 0), {}},  {"l_foot", "l_low", Vec3(0, -0.45, 0), {}},
              {"r_up", "hips", Vec3(-0.1, 0, 0), {}},    {"r_low", "r_up", Vec3(0, -0.45, 0), {}},
              {"r_foot", "r_low", Vec3(0, -0.45, 0), {}}};
  return std::move(build_skeleton(d)).value();
}

// Both knees bent and one pin per foot, each limited to its own leg (chain roots at the
// hips' children).
struct LegPins {
  std::vector<Quat> input;
  FrameTerm left, right;
};
LegPins leg_pins() {
  LegPins p;
  p.input.assign(7, Quat::Identity());
  p.input[2] = so3_exp(Vec3(0.4, 0, 0));
  p.input[5] = so3_exp(Vec3(0.2, 0, 0.1));
  p.left = point_term(3, Vec3(0.2, 0.25, 0.3), 1000);
  p.right = point_term(6, Vec3(-0.15, 0.2, -0.2), 1000);
  p.left.chain_root = 1;
  p.right.chain_root = 4;
  return p;
}

TEST(SolveFrame, TermsThatShareNoJointAreSolvedAsSeparateProblems) {
  // One pin per leg, each limited to its leg: the frame's objective is a sum of two
  // independent problems, so solving both terms together must give exactly what solving
  // each alone gives, and the report's iterations are those of the slower one.
  const Skeleton s = two_legs();
  const LegPins pins = leg_pins();
  const std::vector<Quat>& input = pins.input;
  FrameTerm left = pins.left, right = pins.right;
  const std::vector<FrameTerm> both = {left, right};
  SolverOptions opt;
  SolveWorkspace ws(s, count_rows(both));
  std::vector<Quat> together = input, apart = input;
  Vec3 root(0, 1, 0), root_apart(0, 1, 0);
  SolveReport r_both, r_left, r_right;
  ASSERT_TRUE(solve_frame(s, both, opt, together, root, {}, ws, r_both).ok());
  ASSERT_TRUE(solve_frame(s, std::span<const FrameTerm>(&left, 1), opt, apart, root_apart, {}, ws, r_left).ok());
  ASSERT_TRUE(solve_frame(s, std::span<const FrameTerm>(&right, 1), opt, apart, root_apart, {}, ws, r_right).ok());
  EXPECT_EQ(std::memcmp(together.data(), apart.data(), together.size() * sizeof(Quat)), 0);
  EXPECT_EQ(r_both.iterations, std::max(r_left.iterations, r_right.iterations));
  EXPECT_DOUBLE_EQ(r_both.final_cost, r_left.final_cost + r_right.final_cost);
  EXPECT_DOUBLE_EQ(r_both.max_residual, std::max(r_left.max_residual, r_right.max_residual));
  EXPECT_GT(r_left.iterations, 0);
  EXPECT_GT(r_right.iterations, 0);
  // Without chain roots both terms may turn the hips: one problem, and a different answer.
  left.chain_root = right.chain_root = kNoParent;
  const std::vector<FrameTerm> shared = {left, right};
  std::vector<Quat> joint = input;
  root = Vec3(0, 1, 0);
  ASSERT_TRUE(solve_frame(s, shared, opt, joint, root, {}, ws, r_both).ok());
  EXPECT_GT(angle_between(joint[0], Quat::Identity()), 1e-4);
}

// The workspace keeps the last frame's grouping while the terms' joints and chain roots
// repeat (frames of a clip): a workspace reused over term sets that change, repeat with
// other targets, or differ only in a chain root gives the bits of a fresh one every time.
TEST(SolveFrame, AReusedWorkspaceGivesTheBitsOfAFreshOne) {
  const Skeleton s = two_legs();
  const LegPins pins = leg_pins();
  const std::vector<Quat>& input = pins.input;
  FrameTerm left = pins.left, right = pins.right;
  FrameTerm left_moved = left, right_free = right;
  left_moved.target = Vec3(0.15, 0.3, 0.25);
  right_free.chain_root = kNoParent;  // may turn the hips: one group with the left foot
  const std::vector<std::vector<FrameTerm>> frames = {
      {left, right}, {left_moved, right}, {left, right_free}, {right}, {left, right}, {right_free, left_moved}};
  SolverOptions opt;
  SolveWorkspace reused(s, 6);
  for (size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    std::vector<Quat> a = input, b = input;
    Vec3 root_a(0, 1, 0), root_b(0, 1, 0);
    SolveReport ra, rb;
    ASSERT_TRUE(solve_frame(s, frames[i], opt, a, root_a, {}, reused, ra).ok());
    SolveWorkspace fresh(s, 6);
    ASSERT_TRUE(solve_frame(s, frames[i], opt, b, root_b, {}, fresh, rb).ok());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Quat)), 0);
    EXPECT_EQ(ra.iterations, rb.iterations);
    EXPECT_EQ(ra.final_cost, rb.final_cost);
  }
}

TEST(SolveFrame, ATermBelowAnotherTermsVariableIsSolvedWithIt) {
  // The left foot's chain stops at its hip, but the right foot's may turn the hips (the
  // root), which carry the left leg: solving the left foot first and then turning the hips
  // would drag it off its target. The two must be one problem.
  const Skeleton s = two_legs();
  std::vector<Quat> rot(7, Quat::Identity());
  rot[2] = so3_exp(Vec3(0.4, 0, 0));
  FrameTerm left = point_term(3, Vec3(0.2, 0.25, 0.3), 1000), right = point_term(6, Vec3(-0.4, 0.3, -0.3), 1000);
  left.chain_root = 1;
  for (const bool right_first : {false, true}) {
    const std::vector<FrameTerm> terms = right_first ? std::vector<FrameTerm>{right, left} : std::vector<FrameTerm>{left, right};
    SolverOptions opt;
    SolveWorkspace ws(s, count_rows(terms));
    std::vector<Quat> out = rot;
    Vec3 root(0, 1, 0);
    SolveReport r;
    ASSERT_TRUE(solve_frame(s, terms, opt, out, root, {}, ws, r).ok());
    EXPECT_GT(angle_between(out[0], Quat::Identity()), 1e-3);  // the right foot did turn the hips
    const std::vector<Vec3> p = test::positions_of(s, out, root);
    EXPECT_LT((p[3] - left.target).norm(), 1e-4) << "right first " << right_first;
    EXPECT_LT((p[6] - right.target).norm(), 1e-4) << "right first " << right_first;
  }
}

TEST(SolveFrame, AWarmStartNearTheSolutionConvergesFasterToTheSameObjective) {
  ArmFrame f;
  const Vec3 goal(0.6, 1.2, 0.3);
  const std::vector<FrameTerm> terms = {point_term(2, goal, 1000)};
  SolverOptions opt;
  opt.tolerance = 1e-12;
  opt.limb_start = false;  // the arm is a two-bone limb: test the warm start of the plain solve
  std::vector<Quat> cold;
  const SolveReport r_cold = solve(f, terms, opt, &cold);
  ASSERT_TRUE(r_cold.converged);
  // Start from the cold solution perturbed a little: same minimum, fewer iterations; the
  // prior stays relative to the input pose.
  std::vector<Quat> start = cold;
  for (Quat& q : start) q = q * so3_exp(Vec3(0.01, -0.02, 0.01));
  std::vector<Quat> rot = f.rot;
  Vec3 root = f.root;
  SolveWorkspace ws(f.arm, count_rows(terms));
  SolveReport r_warm;
  ASSERT_TRUE(solve_frame(f.arm, terms, opt, rot, root, {}, ws, r_warm, start).ok());
  EXPECT_LT(r_warm.iterations, r_cold.iterations);
  EXPECT_NEAR(r_warm.final_cost, r_cold.final_cost, 1e-9 * r_cold.final_cost);
  EXPECT_DOUBLE_EQ(r_warm.initial_cost, r_cold.initial_cost);  // measured at the input
  for (size_t k = 0; k < rot.size(); ++k) EXPECT_LT(angle_between(rot[k], cold[k]), 1e-5) << "joint " << k;
  // A start worse than the input is ignored: the result is the cold solve, bit for bit.
  std::vector<Quat> bad(f.rot.size(), so3_exp(Vec3(2.5, 0, 0)));
  rot = f.rot;
  root = f.root;
  ASSERT_TRUE(solve_frame(f.arm, terms, opt, rot, root, {}, ws, r_warm, bad).ok());
  EXPECT_EQ(std::memcmp(rot.data(), cold.data(), rot.size() * sizeof(Quat)), 0);
  // A start of the wrong size is rejected.
  bad.resize(2);
  EXPECT_FALSE(solve_frame(f.arm, terms, opt, rot, root, {}, ws, r_warm, bad).ok());
}

TEST(SolveFrame, SoftModeErrorShrinksAsLambdaGrows) {
  ArmFrame f;
  const Vec3 goal(0.6, 1.2, 0.3);
  double previous = INFINITY;
  for (double lambda : {0.01, 0.1, 1.0, 10.0, 100.0, 1000.0, 1e5}) {
    SolverOptions opt;
    opt.lambda = lambda;
    opt.tolerance = 1e-12;
    std::vector<Quat> rot;
    const SolveReport r = solve(f, {point_term(2, goal)}, opt, &rot);
    const double err = (positions_of(f.arm, rot, f.root)[2] - goal).norm();
    EXPECT_LT(err, previous) << "lambda " << lambda;
    EXPECT_NEAR(err, r.max_residual, 1e-12);
    previous = err;
  }
  EXPECT_LT(previous, 1e-4);
}

TEST(SolveFrame, UnreachablePinStretchesTheArmTowardsTheTarget) {
  ArmFrame f;
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  const Vec3 goal(2.0, 2.5, -1.0);  // |goal| = 3.35 > 2
  std::vector<Quat> rot;
  const SolveReport r = solve(f, {point_term(2, goal)}, opt, &rot);
  const std::vector<Vec3> p = positions_of(f.arm, rot, f.root);
  for (const Vec3& x : p) EXPECT_TRUE(x.allFinite());
  EXPECT_FALSE(r.converged);
  EXPECT_NEAR(r.max_residual, goal.norm() - 2.0, 1e-4);
  // Straight arm pointing at the target.
  EXPECT_GT((p[2] - p[0]).normalized().dot(goal.normalized()), 1.0 - 1e-6);
  EXPECT_NEAR((p[2] - p[0]).norm(), 2.0, 1e-4);
  // Neighbouring frames (a target moved by 1e-3) give neighbouring poses: no flips.
  std::vector<Quat> rot2;
  solve(f, {point_term(2, goal + Vec3(1e-3, 0, 0))}, opt, &rot2);
  const std::vector<Vec3> p2 = positions_of(f.arm, rot2, f.root);
  EXPECT_LT((p2[2] - p[2]).norm(), 1e-2);
  EXPECT_LT((p2[1] - p[1]).norm(), 1e-2);
}

TEST(SolveFrame, LevenbergMarquardtAndGradientDescentReachTheSameObjective) {
  const Skeleton s = make_chain({0.5, 0.4, 0.3, 0.2});
  std::vector<Quat> rot = {so3_exp(Vec3(0.1, 0.2, 0.0)), so3_exp(Vec3(0, 0, 0.4)), so3_exp(Vec3(0.2, 0, 0.3)),
                           so3_exp(Vec3(0, 0.3, 0)), Quat::Identity()};
  const Vec3 root = Vec3::Zero();
  const std::vector<FrameTerm> terms = {point_term(4, Vec3(0.3, 0.9, 0.4)), point_term(2, Vec3(0.5, 0.5, 0.0), 0.5)};
  // lambda * weight >> prior curvature: the ill-conditioned regime a clap or plant is in.
  SolverOptions lm;
  lm.lambda = 200.0;
  lm.tolerance = 1e-14;
  SolverOptions gd = lm;
  gd.method = SolverOptions::Method::kGradientDescent;
  gd.max_iterations = 200000;
  SolveWorkspace ws(s, count_rows(terms));
  std::vector<Quat> rot_lm = rot, rot_gd = rot;
  Vec3 t_lm = root, t_gd = root;
  SolveReport r_lm, r_gd;
  ASSERT_TRUE(solve_frame(s, terms, lm, rot_lm, t_lm, {}, ws, r_lm).ok());
  ASSERT_TRUE(solve_frame(s, terms, gd, rot_gd, t_gd, {}, ws, r_gd).ok());
  std::cout << "LM: " << r_lm.iterations << " iterations, E = " << r_lm.final_cost << "\n"
            << "GD: " << r_gd.iterations << " iterations, E = " << r_gd.final_cost << "\n";
  EXPECT_LT(r_lm.final_cost, r_lm.initial_cost);
  EXPECT_NEAR(r_lm.final_cost, r_gd.final_cost, 1e-6 * r_lm.initial_cost);
  EXPECT_LT(10 * r_lm.iterations, r_gd.iterations);
  // The reported cost is the objective of the returned pose.
  EXPECT_NEAR(frame_objective(s, terms, lm, rot, root, rot_lm, t_lm, {}), r_lm.final_cost, 1e-12);
}

TEST(SolveFrame, SatisfiedTermsLeaveTheFrameBitIdentical) {
  ArmFrame f;
  const std::vector<Vec3> p = positions_of(f.arm, f.rot, f.root);
  // Joint 2 is above the level: the hinge is inactive, so E = 0 at the transfer.
  std::vector<FrameTerm> terms = {above_term(2, Vec3::UnitY(), p[2].y() - 0.1)};
  std::vector<Quat> rot;
  const SolveReport r = solve(f, terms, SolverOptions{}, &rot);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(r.converged);
  for (size_t k = 0; k < rot.size(); ++k) EXPECT_EQ(std::memcmp(&rot[k], &f.rot[k], sizeof(Quat)), 0);
}

TEST(SolveFrame, FloorTermLiftsAJointInHardMode) {
  ArmFrame f;
  const std::vector<Vec3> p = positions_of(f.arm, f.rot, f.root);
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  std::vector<Quat> rot;
  const SolveReport r = solve(f, {above_term(2, Vec3::UnitY(), p[2].y() + 0.5)}, opt, &rot);
  EXPECT_GE(positions_of(f.arm, rot, f.root)[2].y(), p[2].y() + 0.5 - 1e-9);
  EXPECT_LT(r.max_residual, 1e-9);
}

TEST(SolveFrame, RootTranslationCanBeSolved) {
  ArmFrame f;
  SolverOptions opt;
  opt.mode = SolverOptions::Mode::kHard;
  opt.solve_root_translation = true;
  std::vector<Quat> rot = f.rot;
  Vec3 root = f.root;
  const Vec3 goal(4.0, 0.5, 0.0);  // out of reach of the arm alone
  std::vector<FrameTerm> terms = {point_term(2, goal)};
  SolveWorkspace ws(f.arm, 3);
  SolveReport r;
  ASSERT_TRUE(solve_frame(f.arm, terms, opt, rot, root, {}, ws, r).ok());
  EXPECT_LT((positions_of(f.arm, rot, root)[2] - goal).norm(), 1e-9);
  EXPECT_GT(root.norm(), 1.0);
}

TEST(SolveFrame, RejectsBadArguments) {
  ArmFrame f;
  std::vector<FrameTerm> terms = {point_term(2, Vec3(1, 1, 0))};
  SolveWorkspace small(f.arm, 0);
  SolveReport r;
  std::vector<Quat> rot = f.rot;
  Vec3 root = f.root;
  Status st = solve_frame(f.arm, terms, SolverOptions{}, rot, root, {}, small, r);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("workspace"), std::string::npos) << st.message();
  SolveWorkspace ws(f.arm, 3);
  std::vector<Quat> short_rot(2);
  st = solve_frame(f.arm, terms, SolverOptions{}, short_rot, root, {}, ws, r);
  EXPECT_NE(st.message().find("local_rotations: size 2, need 3"), std::string::npos) << st.message();
  terms[0].joint = 7;
  st = solve_frame(f.arm, terms, SolverOptions{}, rot, root, {}, ws, r);
  EXPECT_NE(st.message().find("term joint 7"), std::string::npos) << st.message();
  terms[0].joint = 2;
  SolverOptions bad;
  bad.max_iterations = 0;
  st = solve_frame(f.arm, terms, bad, rot, root, {}, ws, r);
  EXPECT_NE(st.message().find("max_iterations"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace motionmill
