#pragma once
// A feasible start for the solver on two-bone limbs (issue 7: the plants that creep).
//
// A foot plant holds the ankle (and, for a rigid foot, the toe) on targets while the prior
// pulls the leg towards the transferred pose. With the penalty 1e6 times stiffer than the
// prior, Gauss-Newton moves along the curved set of poses that meet the targets in tiny
// steps when the leg is nearly straight (20-100 iterations). Here the set is walked
// exactly instead:
//   1. the start is projected onto it: the knee on the circle of points at the thigh's
//      length from the hip and the shin's from the end target, in the start's knee plane;
//      each bone turned onto its new direction by the shortest arc (the end, without a
//      tip term, keeps its input rotation: its prior optimum);
//   2. Newton minimises the prior along motions that keep every target met: the swivel
//      (hip and knee about the hip -> end axis), the thigh's, the shin's and (with a tip,
//      the toe of a rigid foot) the foot's twist. Closed-form gradient and Hessian. Three or
//      four parameters, well conditioned: 2-3 steps;
//   3. soft mode: the penalty minimum lies off the targets by nu / (2 lambda weight), nu
//      the multipliers of step 2's minimum (least squares from the prior's gradient); the
//      pose moves by the least-norm first-order step that puts the joints there.
// The set is the whole feasible set near the start, so step 2 ends at the constrained
// minimum, and step 3 at the penalty minimum to first order in 1 / (lambda weight).
//   2b. a standing leg (a plant, with a tip) whose prior is nearly straight bends its knee towards
//      the toes: there the prior is the same for a bend in any direction, and its minimum
//      along the swivel (often sideways) jumped from frame to frame. Step 2 then holds the
//      swivel there (a prior bent by 5-20 degrees: part of the way; by more: untouched).
//      That point is not the prior's minimum; a caller whose solve goes on from it (a
//      floor in the way) takes the plain minimum instead (knee_towards_toes = false), from
//      which the full solve does not creep back along the swivel.
//
// The limb is recognised from the group's terms and variables (solve_frame's group): the
// variables are exactly {hip, knee} or {hip, knee, end}, a point term on `end` (a child of
// knee, a grandchild of hip), optionally a point term on `tip` (a child of end), and any
// one-sided terms (floors) on joints below them. Anything else (a hand whose chain reaches the
// spine, a toe planted alone) is not a limb and keeps the plain solve.

#include <Eigen/Core>

#include <optional>
#include <span>

#include "engine/constraints/frame_term.h"
#include "engine/core/types.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct TwoBoneLimb {
  JointIndex hip = kNoParent, knee = kNoParent, end = kNoParent;
  JointIndex tip = kNoParent;  // kNoParent: no tip term
  int end_term = -1, tip_term = -1;  // indices into the terms
  bool end_is_variable = false;
};

// The limb of a group (terms and their variables in index order), or nullopt.
std::optional<TwoBoneLimb> find_two_bone_limb(const Skeleton& skeleton, std::span<const FrameTerm> terms,
                                              std::span<const JointIndex> variables);

// Writes into `local_rotations` (entries hip, knee, and end when it is a variable) the
// minimum, near the start, of
//   lambda < 0 (hard):  the prior over the poses that meet the limb's point targets;
//   lambda >= 0 (soft): prior + lambda * (weight_end |x_end - target|^2 + weight_tip |...|^2),
//                       the family extended by shifts of the two targets (exact in them).
// `initial_rotations`: the prior's pose. `global_rotations` / `positions`: forward
// kinematics of `local_rotations` on input (read for the hip's parent, the hip and the
// bone vectors). One-sided terms are not seen (the caller compares full objectives).
// Returns false and leaves `local_rotations` untouched when the end target is out of
// reach (not strictly between |thigh - shin| and thigh + shin), or the iterations reach
// the edge of reach or a non-finite pose. `out_iterations`: iterations done.
// `knee_towards_toes`: step 2b (below the header's steps); `out_turned`, if given, says
// whether it moved the knee.
bool limb_minimum(const Skeleton& skeleton, const TwoBoneLimb& limb, std::span<const FrameTerm> terms,
                  double lambda, std::span<const Quat> initial_rotations, std::span<const Quat> global_rotations,
                  std::span<const Vec3> positions, std::span<Quat> local_rotations, int& out_iterations,
                  bool knee_towards_toes = true, bool* out_turned = nullptr);

// Step 2b on a pose of the full solve (a group that is not a limb: a toe planted alone, a
// floor in the way): for each standing leg of `variables` (sorted) whose top, hip, is the
// chain's top (its parent no variable), with a plant's point term on a child of its end (the toes)
// and no term on the leg above the end, the knee turns about the hip -> end line towards
// the toes by 2b's weight, thigh and shin following by the shortest arcs; the end keeps its
// world rotation, so no joint at or below the end moves and every term keeps its residual.
// `global` / `pos`: forward kinematics of `local_rotations` (hip, knee, end and the toe
// posed). Writes the hip's, knee's and end's local rotations; returns whether any turned.
bool turn_knees_towards_toes(const Skeleton& skeleton, std::span<const FrameTerm> terms,
                             std::span<const JointIndex> variables, std::span<const Quat> initial_rotations,
                             std::span<const Quat> global_rotations, std::span<const Vec3> positions,
                             std::span<Quat> local_rotations);

// For tests: step 2's gradient and closed-form Hessian at the projected start (`params`
// coordinates: swivel, thigh, shin, foot twist), and the forward difference of the gradient
// along the same coordinates with `step` (columns). nullopt when out of reach.
struct LimbDerivatives {
  int params = 0;
  Eigen::Vector4d gradient;
  Eigen::Matrix4d hessian, differenced;
};
std::optional<LimbDerivatives> limb_derivatives_at_start(const Skeleton& skeleton, const TwoBoneLimb& limb,
                                                         std::span<const FrameTerm> terms,
                                                         std::span<const Quat> initial_rotations,
                                                         std::span<const Quat> global_rotations,
                                                         std::span<const Vec3> positions,
                                                         std::span<const Quat> local_rotations, double step);

}  // namespace motionmill
