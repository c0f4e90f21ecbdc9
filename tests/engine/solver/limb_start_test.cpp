// The feasible start for planted legs (engine/solver/limb_start.h): which groups it takes,
// that its poses meet the targets exactly, that they are minima (KKT on the feasible set;
// the plain solver started there finds nothing lower), and what it does out of reach.
#include "engine/solver/limb_start.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <vector>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "engine/solver/solve_frame.h"
#include "tests/engine/solver/solver_test_util.h"

namespace motionmill {
namespace {

using test::above_term;
using test::point_term;

// pelvis(0) -> hip(1) -> knee(2) -> ankle(3) -> toe(4); pelvis -> other hip(5) -> other knee(6).
Skeleton make_legs() {
  SkeletonDesc d;
  d.joints.push_back({"pelvis", "", Vec3::Zero(), {}});
  d.joints.push_back({"hip", "pelvis", Vec3(0.1, 0, 0), {}});
  d.joints.push_back({"knee", "hip", Vec3(0, -0.45, 0.01), {}});
  d.joints.push_back({"ankle", "knee", Vec3(0, -0.42, -0.02), {}});
  d.joints.push_back({"toe", "ankle", Vec3(0, -0.05, 0.15), {}});
  d.joints.push_back({"hip2", "pelvis", Vec3(-0.1, 0, 0), {}});
  d.joints.push_back({"knee2", "hip2", Vec3(0, -0.45, 0), {}});
  return std::move(build_skeleton(d)).value();
}

// A bent, twisted pose (the prior) and its forward kinematics.
struct LegPose {
  Skeleton s = make_legs();
  std::vector<Quat> rot;
  std::vector<Quat> global;
  std::vector<Vec3> pos;
  explicit LegPose(double scale = 1.0) {
    rot = {Quat(Eigen::AngleAxisd(0.2, Vec3(0, 1, 0))),
           so3_exp(scale * Vec3(-0.5, 0.2, 0.1)),
           so3_exp(scale * Vec3(0.9, 0.05, -0.1)),
           so3_exp(scale * Vec3(-0.3, 0.1, 0.2)),
           Quat::Identity(),
           so3_exp(Vec3(0.2, 0, 0)),
           Quat::Identity()};
    refresh();
  }
  void refresh() {
    global.resize(rot.size());
    pos.resize(rot.size());
    forward_kinematics_frame(s, rot, Vec3(0, 1, 0), {}, global, pos);
  }
};

FrameTerm leg_term(FrameTerm t) {
  t.chain_root = 1;  // the hip, as ClipConstraints sets for foot joints
  return t;
}

double prior(const std::vector<Quat>& init, const std::vector<Quat>& rot) {
  double p = 0;
  for (size_t k = 0; k < rot.size(); ++k)
    p += (rot[k].toRotationMatrix() - init[k].toRotationMatrix()).squaredNorm();
  return p;
}

TEST(FindTwoBoneLimb, RecognisesPlantedLegsOnly) {
  const Skeleton s = make_legs();
  const std::vector<JointIndex> hip_knee = {1, 2}, hip_knee_ankle = {1, 2, 3}, spine = {0, 1, 2};
  const FrameTerm ankle = leg_term(point_term(3, Vec3::Zero()));
  const FrameTerm toe = leg_term(point_term(4, Vec3::Zero()));
  const FrameTerm toe_floor = leg_term(above_term(4, Vec3::UnitY(), 0));

  const std::vector<FrameTerm> rigid_foot = {ankle, toe, toe_floor};
  auto limb = find_two_bone_limb(s, rigid_foot, hip_knee_ankle);
  ASSERT_TRUE(limb.has_value());
  EXPECT_EQ(limb->hip, 1);
  EXPECT_EQ(limb->knee, 2);
  EXPECT_EQ(limb->end, 3);
  EXPECT_EQ(limb->tip, 4);
  EXPECT_EQ(limb->end_term, 0);
  EXPECT_EQ(limb->tip_term, 1);
  EXPECT_TRUE(limb->end_is_variable);

  const std::vector<FrameTerm> ankle_only = {ankle};
  limb = find_two_bone_limb(s, ankle_only, hip_knee);
  ASSERT_TRUE(limb.has_value());
  EXPECT_EQ(limb->tip, kNoParent);
  EXPECT_FALSE(limb->end_is_variable);

  const std::vector<FrameTerm> ankle_and_toe_floor = {ankle, toe_floor};  // the floor turns the ankle too
  limb = find_two_bone_limb(s, ankle_and_toe_floor, hip_knee_ankle);
  ASSERT_TRUE(limb.has_value());
  EXPECT_EQ(limb->tip, kNoParent);
  EXPECT_TRUE(limb->end_is_variable);

  const std::vector<FrameTerm> toe_only = {toe};  // three bones, one point: not two-bone
  EXPECT_FALSE(find_two_bone_limb(s, toe_only, hip_knee_ankle).has_value());
  FrameTerm free_ankle = ankle;
  free_ankle.chain_root = kNoParent;  // the pelvis may turn too
  const std::vector<FrameTerm> whole_body = {free_ankle};
  EXPECT_FALSE(find_two_bone_limb(s, whole_body, spine).has_value());
  const std::vector<FrameTerm> floors_only = {toe_floor};
  EXPECT_FALSE(find_two_bone_limb(s, floors_only, hip_knee_ankle).has_value());
  const std::vector<FrameTerm> two_on_ankle = {ankle, ankle};
  EXPECT_FALSE(find_two_bone_limb(s, two_on_ankle, hip_knee).has_value());
}

// Step 2's closed-form Hessian is the derivative of its gradient along its own moves (the
// coordinates re-based at each state): compared with forward differences, symmetrised,
// for the rigid foot (4 coordinates) and the ankle alone (3), at poses whose prior pulls.
TEST(LimbMinimum, ClosedFormHessianMatchesDifferencesOfTheGradient) {
  for (const double scale : {0.3, 1.0, 1.6}) {
    for (const bool tip : {true, false}) {
      LegPose leg(scale);
      const Vec3 ankle_target = leg.pos[3] + Vec3(0.05, 0.12, -0.04);
      const Vec3 toe_target =
          ankle_target + (Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())) * (leg.pos[4] - leg.pos[3]));
      std::vector<FrameTerm> terms = {leg_term(point_term(3, ankle_target))};
      if (tip) terms.push_back(leg_term(point_term(4, toe_target)));
      const std::vector<JointIndex> vars = tip ? std::vector<JointIndex>{1, 2, 3} : std::vector<JointIndex>{1, 2};
      const auto limb = find_two_bone_limb(leg.s, terms, vars);
      ASSERT_TRUE(limb.has_value());
      const auto d = limb_derivatives_at_start(leg.s, *limb, terms, leg.rot, leg.global, leg.pos, leg.rot, 1e-7);
      ASSERT_TRUE(d.has_value());
      ASSERT_EQ(d->params, tip ? 4 : 3);
      EXPECT_GT(d->gradient.head(d->params).norm(), 0.05) << "the prior must pull at the start";
      const Eigen::MatrixXd h = d->hessian.topLeftCorner(d->params, d->params);
      const Eigen::MatrixXd fd = d->differenced.topLeftCorner(d->params, d->params);
      const Eigen::MatrixXd sym = 0.5 * (fd + fd.transpose());
      EXPECT_LT((h - sym).lpNorm<Eigen::Infinity>(), 1e-5 * std::max(1.0, h.lpNorm<Eigen::Infinity>()))
          << "scale " << scale << (tip ? " rigid foot" : " ankle") << "\nclosed form\n" << h << "\ndifferenced\n" << sym;
      EXPECT_EQ((h - h.transpose()).lpNorm<Eigen::Infinity>(), 0.0);
    }
  }
}

// Hard mode: the targets are met to rounding, and the prior's gradient is in the row
// space of the constraint Jacobian (KKT: no feasible direction lowers it).
TEST(LimbMinimum, HardMeetsTheTargetsAtAConstrainedMinimum) {
  for (const double scale : {0.3, 1.0, 1.6}) {
    LegPose leg(scale);
    const Vec3 ankle_target = leg.pos[3] + Vec3(0.05, 0.12, -0.04);
    const Vec3 toe_target = ankle_target + (Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())) * (leg.pos[4] - leg.pos[3]));
    const std::vector<FrameTerm> terms = {leg_term(point_term(3, ankle_target)), leg_term(point_term(4, toe_target))};
    const std::vector<JointIndex> vars = {1, 2, 3};
    const auto limb = find_two_bone_limb(leg.s, terms, vars);
    ASSERT_TRUE(limb.has_value());
    std::vector<Quat> rot = leg.rot;
    int iterations = 0;
    // Step 2's minimum (2b, below, leaves it for a nearly straight prior: scale 0.3's).
    ASSERT_TRUE(limb_minimum(leg.s, *limb, terms, -1.0, leg.rot, leg.global, leg.pos, rot, iterations,
                             /*knee_towards_toes=*/false));
    EXPECT_GE(iterations, 1);
    EXPECT_LE(iterations, 10);
    for (size_t k : {0u, 4u, 5u, 6u}) EXPECT_EQ(rot[k].coeffs(), leg.rot[k].coeffs()) << "joint " << k;
    std::vector<Quat> g(rot.size());
    std::vector<Vec3> p(rot.size());
    forward_kinematics_frame(leg.s, rot, Vec3(0, 1, 0), {}, g, p);
    EXPECT_LT((p[3] - ankle_target).norm(), 1e-12);
    EXPECT_LT((p[4] - toe_target).norm(), 1e-12);
    for (const Quat& q : rot) EXPECT_NEAR(q.norm(), 1.0, 1e-14);

    // KKT: the prior gradient (dP/d delta_k = 8 w v of init^-1 R, right perturbations)
    // minus its projection onto the rows of C leaves nothing.
    Eigen::VectorXd e(6);
    Eigen::MatrixXd c(6, 3 * 7 + 3);
    constraint_jacobian(leg.s, terms, g, p, e, c);
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(3 * 7 + 3);
    for (int k = 1; k <= 3; ++k) {
      const Quat q = canonical(leg.rot[static_cast<size_t>(k)].conjugate() * rot[static_cast<size_t>(k)]);
      grad.segment<3>(3 * k) = 8.0 * q.w() * q.vec();
    }
    const Eigen::MatrixXd cv = c(Eigen::all, Eigen::seq(3, 11));  // the variables' columns
    const Eigen::VectorXd gv = grad.segment(3, 9);
    const Eigen::VectorXd nu = (cv * cv.transpose()).completeOrthogonalDecomposition().solve(-cv * gv);
    EXPECT_LT((gv + cv.transpose() * nu).norm(), 1e-7 * std::max(1.0, gv.norm())) << "scale " << scale;
    EXPECT_GT(gv.norm(), 1e-3);  // the targets do pull: the test is not trivially at the prior
  }
}

// Step 2b: a standing leg whose prior is straight (bent 4 degrees) must bend where its
// ankle target is lifted. The prior alone is the same for a bend in any direction, with a
// minimum to either side: a start bent to the left came back bent to the left and one bent
// to the right to the right (the CMU walk onto the UE mannequin: the stance knee swung
// 15 cm across from one frame to the next). Now both end at one pose, the knee towards
// the toes (+z here).
// Plants only (a pinned hand's elbow bends away from its fingers): pins stay as they were.
FrameTerm plant(FrameTerm t) {
  t.type = ConstraintType::kPlant;
  return leg_term(t);
}

TEST(LimbMinimum, AStraightLegBendsItsKneeTowardsTheToesFromAnyStart) {
  LegPose leg(0.0);  // every joint at its offsets: the leg straight down, the toes along +z
  const Vec3 ankle_target = leg.pos[3] + Vec3(0.01, 0.06, 0.0);
  const Vec3 toe_target = ankle_target + (leg.pos[4] - leg.pos[3]);
  const std::vector<FrameTerm> terms = {plant(point_term(3, ankle_target)), plant(point_term(4, toe_target))};
  const std::vector<JointIndex> vars = {1, 2, 3};
  const auto limb = find_two_bone_limb(leg.s, terms, vars);
  ASSERT_TRUE(limb.has_value());
  // Starts bent sideways, to -x and to +x (hip and knee about z).
  const auto solve = [&](double side, bool towards_toes) {
    LegPose start(0.0);
    start.rot[1] = so3_exp(Vec3(0, 0, side * 0.2));
    start.rot[2] = so3_exp(Vec3(0, 0, -side * 0.4));
    start.refresh();
    std::vector<Quat> rot = start.rot;
    int iterations = 0;
    EXPECT_TRUE(limb_minimum(leg.s, *limb, terms, -1.0, leg.rot, start.global, start.pos, rot, iterations,
                             towards_toes));
    EXPECT_LE(iterations, 10);
    return rot;
  };
  const auto knee_side = [&](const std::vector<Quat>& rot) {  // the knee off the hip -> ankle line
    const std::vector<Vec3> p = test::positions_of(leg.s, rot, Vec3(0, 1, 0));
    EXPECT_LT((p[3] - ankle_target).norm(), 1e-12);
    EXPECT_LT((p[4] - toe_target).norm(), 1e-12);
    const Vec3 line = (p[3] - p[1]).normalized();
    const Vec3 knee = p[2] - p[1];
    return Vec3(knee - knee.dot(line) * line);
  };
  const std::vector<Quat> left = solve(-1, true), right = solve(1, true);
  // (Step 2 stops within 1e-7 radians of its minimum along the twists.)
  for (size_t k = 0; k < left.size(); ++k) EXPECT_LT(angle_between(left[k], right[k]), 1e-7) << "joint " << k;
  const Vec3 off = knee_side(left);
  EXPECT_GT(off.norm(), 0.05) << "the knee bends (metres off the line)";
  EXPECT_GT(off.normalized().z(), 0.97) << "towards the toes (within 14 degrees): " << off.transpose();
  // Without 2b the two starts keep their own sides.
  const Vec3 plain_left = knee_side(solve(-1, false)), plain_right = knee_side(solve(1, false));
  // A pinned foot (not a plant) is not taken for a leg: the same as with 2b off.
  const std::vector<FrameTerm> pinned = {leg_term(point_term(3, ankle_target)), leg_term(point_term(4, toe_target))};
  {
    LegPose start(0.0);
    start.rot[1] = so3_exp(Vec3(0, 0, 0.2));
    start.rot[2] = so3_exp(Vec3(0, 0, -0.4));
    start.refresh();
    std::vector<Quat> rot = start.rot;
    int iterations = 0;
    ASSERT_TRUE(limb_minimum(leg.s, *limb, pinned, -1.0, leg.rot, start.global, start.pos, rot, iterations));
    EXPECT_GT(knee_side(rot).x(), 0.02) << "its own side";
  }
  std::cout << "knee off the line: towards the toes " << off.transpose() << "; plain, from the left "
            << plain_left.transpose() << ", from the right " << plain_right.transpose() << "\n";
  EXPECT_LT(plain_left.x(), -0.02) << plain_left.transpose();
  EXPECT_GT(plain_right.x(), 0.02) << plain_right.transpose();
}

// Step 2b on a pose of the full solve (a toe planted alone is not a limb): a straight
// prior's knee, left bent to the side, turns towards the toes about the hip -> ankle line;
// the ankle and the toe stay where they were, the ankle's world rotation too. A bent prior
// (past 20 degrees) and a term on the knee leave the pose alone.
TEST(TurnKneesTowardsToes, TurnsAStraightPriorsKneeAndMovesNothingBelowIt) {
  const LegPose prior(0.0);  // straight down, toes along +z
  LegPose pose(0.0);
  pose.rot[1] = so3_exp(Vec3(0, 0, 0.2));  // bent to +x, as a sideways minimum
  pose.rot[2] = so3_exp(Vec3(0, 0, -0.4));
  pose.refresh();
  std::vector<FrameTerm> toe_planted = {leg_term(point_term(4, pose.pos[4]))};
  toe_planted[0].type = ConstraintType::kPlant;
  const std::vector<JointIndex> vars = {1, 2, 3};
  std::vector<Quat> rot = pose.rot;
  ASSERT_TRUE(turn_knees_towards_toes(pose.s, toe_planted, vars, prior.rot, pose.global, pose.pos, rot));
  std::vector<Quat> g(rot.size());
  std::vector<Vec3> p(rot.size());
  forward_kinematics_frame(pose.s, rot, Vec3(0, 1, 0), {}, g, p);
  EXPECT_LT((p[3] - pose.pos[3]).norm(), 1e-12);
  EXPECT_LT((p[4] - pose.pos[4]).norm(), 1e-12);
  EXPECT_LT(angle_between(g[3], pose.global[3]), 1e-12);
  EXPECT_NEAR((p[2] - p[1]).norm(), (pose.pos[2] - pose.pos[1]).norm(), 1e-12);
  const Vec3 line = (p[3] - p[1]).normalized();
  const auto off = [&](const Vec3& v) { return Vec3(v - v.dot(line) * line); };
  EXPECT_GT(off(pose.pos[2] - pose.pos[1]).normalized().x(), 0.9) << "the start's knee is to +x";
  EXPECT_GT(off(p[2] - p[1]).normalized().z(), 0.97) << "now towards the toes: " << off(p[2] - p[1]).transpose();
  for (const size_t k : {0u, 4u, 5u, 6u}) EXPECT_EQ(rot[k].coeffs(), pose.rot[k].coeffs()) << k;

  const LegPose bent(1.0);  // the knee bent by 52 degrees: its own side stands
  std::vector<Quat> untouched = pose.rot;
  EXPECT_FALSE(turn_knees_towards_toes(pose.s, toe_planted, vars, bent.rot, pose.global, pose.pos, untouched));
  const std::vector<FrameTerm> knee_held = {toe_planted[0], leg_term(point_term(2, pose.pos[2]))};
  EXPECT_FALSE(turn_knees_towards_toes(pose.s, knee_held, vars, prior.rot, pose.global, pose.pos, untouched));
  const std::vector<FrameTerm> toe_pinned = {leg_term(point_term(4, pose.pos[4]))};  // a pin, not a plant
  EXPECT_FALSE(turn_knees_towards_toes(pose.s, toe_pinned, vars, prior.rot, pose.global, pose.pos, untouched));
  for (size_t k = 0; k < untouched.size(); ++k) EXPECT_EQ(untouched[k].coeffs(), pose.rot[k].coeffs()) << k;
}

// Soft mode: the plain Levenberg-Marquardt started at the limb's pose, run to a far
// tighter tolerance, finds no meaningfully lower objective.
TEST(LimbMinimum, SoftIsThePenaltyMinimum) {
  LegPose leg;
  const Vec3 ankle_target = leg.pos[3] + Vec3(0.02, 0.2, 0.05);
  const Vec3 toe_target = ankle_target + (leg.pos[4] - leg.pos[3]);
  std::vector<FrameTerm> terms = {leg_term(point_term(3, ankle_target, 1000)),
                                  leg_term(point_term(4, toe_target, 1000)),
                                  leg_term(above_term(4, Vec3::UnitY(), -10.0, 1000))};  // never active
  SolverOptions opt;
  SolveWorkspace ws(leg.s, count_rows(terms));
  std::vector<Quat> with_limb = leg.rot;
  Vec3 root(0, 1, 0);
  SolveReport r;
  ASSERT_TRUE(solve_frame(leg.s, terms, opt, with_limb, root, {}, ws, r).ok());
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.iterations, 10);

  SolverOptions tight;
  tight.limb_start = false;
  tight.tolerance = 1e-15;
  tight.max_iterations = 5000;
  std::vector<Quat> polished = leg.rot;
  SolveReport rt;
  ASSERT_TRUE(solve_frame(leg.s, terms, tight, polished, root, {}, ws, rt, with_limb).ok());
  EXPECT_LE(r.final_cost - rt.final_cost, 1e-9 * rt.final_cost);
  for (size_t k = 0; k < polished.size(); ++k) EXPECT_LT(angle_between(polished[k], with_limb[k]), 1e-5) << k;
  // And the plain solve from the transfer does not reach a lower minimum either.
  std::vector<Quat> plain = leg.rot;
  SolveReport rp;
  ASSERT_TRUE(solve_frame(leg.s, terms, tight, plain, root, {}, ws, rp).ok());
  EXPECT_LE(r.final_cost, rp.final_cost * (1 + 1e-9));
}

// Hard mode through solve_frame: the limb's pose is the answer when it meets the targets.
TEST(LimbMinimum, HardSolveMatchesTheAugmentedLagrangian) {
  LegPose leg;
  const Vec3 ankle_target = leg.pos[3] + Vec3(-0.03, 0.15, 0.02);
  const std::vector<FrameTerm> terms = {leg_term(point_term(3, ankle_target, 1000))};
  SolverOptions hard;
  hard.mode = SolverOptions::Mode::kHard;
  SolveWorkspace ws(leg.s, count_rows(terms));
  Vec3 root(0, 1, 0);
  std::vector<Quat> with_limb = leg.rot, plain = leg.rot;
  SolveReport r, rp;
  ASSERT_TRUE(solve_frame(leg.s, terms, hard, with_limb, root, {}, ws, r).ok());
  hard.limb_start = false;
  ASSERT_TRUE(solve_frame(leg.s, terms, hard, plain, root, {}, ws, rp).ok());
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.max_residual, 1e-10);
  ASSERT_TRUE(rp.converged);
  EXPECT_LT(r.iterations, rp.iterations);
  EXPECT_NEAR(prior(leg.rot, with_limb), prior(leg.rot, plain), 1e-8);
  for (size_t k = 0; k < plain.size(); ++k) EXPECT_LT(angle_between(plain[k], with_limb[k]), 1e-4) << k;
}

// The report describes the pose returned, on every path through a planted leg: the limb's
// answer taken directly (soft and hard), after a warm start that is rejected and after
// one that is accepted (the solver skips the FK and cost of a pose it has already posed).
// The other leg, on no term's path to the root, is never posed and must come back as it was.
TEST(LimbMinimum, ReportIsThatOfTheReturnedPose) {
  LegPose leg;
  const Vec3 ankle_target = leg.pos[3] + Vec3(0.02, 0.2, 0.05);
  const std::vector<FrameTerm> terms = {leg_term(point_term(3, ankle_target, 1000)),
                                        leg_term(point_term(4, ankle_target + (leg.pos[4] - leg.pos[3]), 1000))};
  SolverOptions soft, hard;
  hard.mode = SolverOptions::Mode::kHard;
  SolveWorkspace ws(leg.s, count_rows(terms));
  std::vector<Quat> far = leg.rot;  // a warm start worse than the input
  for (Quat& q : far) q = q * so3_exp(Vec3(0.7, -0.4, 0.3));
  for (const SolverOptions& opt : {soft, hard}) {
    std::vector<Quat> first = leg.rot;
    Vec3 root(0, 1, 0);
    SolveReport r0;
    ASSERT_TRUE(solve_frame(leg.s, terms, opt, first, root, {}, ws, r0).ok());
    const std::vector<Quat>* const starts[] = {nullptr, &far, &first};
    for (const std::vector<Quat>* start : starts) {
      std::vector<Quat> rot = leg.rot;
      SolveReport r;
      const std::span<const Quat> warm = start ? std::span<const Quat>(*start) : std::span<const Quat>();
      ASSERT_TRUE(solve_frame(leg.s, terms, opt, rot, root, {}, ws, r, warm).ok());
      const double objective = frame_objective(leg.s, terms, opt, leg.rot, root, rot, root, {});
      EXPECT_NEAR(r.final_cost, objective, 1e-12 * objective);
      std::vector<Quat> global(rot.size());
      std::vector<Vec3> pos(rot.size());
      forward_kinematics_frame(leg.s, rot, root, {}, global, pos);
      const double worst = std::max((pos[3] - terms[0].target).norm(), (pos[4] - terms[1].target).norm());
      EXPECT_NEAR(r.max_residual, worst, 1e-12);
      for (const size_t k : {size_t{0}, size_t{5}, size_t{6}}) {
        EXPECT_EQ(rot[k].coeffs(), leg.rot[k].coeffs()) << k;
      }
      if (opt.mode == SolverOptions::Mode::kHard) {
        EXPECT_LE(r.max_residual, 1e-9);
      }
      if (start == &far) {  // rejected: the same bits as with no warm start
        for (size_t k = 0; k < rot.size(); ++k) EXPECT_EQ(rot[k].coeffs(), first[k].coeffs()) << k;
        EXPECT_EQ(r.final_cost, r0.final_cost);
      }
    }
  }
}

TEST(LimbMinimum, OutOfReachLeavesThePoseAlone) {
  LegPose leg;
  const std::vector<FrameTerm> terms = {leg_term(point_term(3, leg.pos[1] + Vec3(0, -0.9, 0)))};  // leg 0.87 long
  const std::vector<JointIndex> vars = {1, 2};
  const auto limb = find_two_bone_limb(leg.s, terms, vars);
  ASSERT_TRUE(limb.has_value());
  std::vector<Quat> rot = leg.rot;
  int iterations = 0;
  EXPECT_FALSE(limb_minimum(leg.s, *limb, terms, -1.0, leg.rot, leg.global, leg.pos, rot, iterations));
  for (size_t k = 0; k < rot.size(); ++k) EXPECT_EQ(rot[k].coeffs(), leg.rot[k].coeffs());
  // The solver then still does what it can: the leg straight towards the target.
  SolverOptions opt;
  SolveWorkspace ws(leg.s, 3);
  Vec3 root(0, 1, 0);
  SolveReport r;
  ASSERT_TRUE(solve_frame(leg.s, terms, opt, rot, root, {}, ws, r).ok());
  EXPECT_LT(r.final_cost, r.initial_cost);
}

}  // namespace
}  // namespace motionmill
