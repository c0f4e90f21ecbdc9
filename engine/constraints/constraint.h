#pragma once
// Constraint: one "special motion" condition on the TARGET skeleton over an inclusive
// frame span (DESIGN §4). Joints are target joint indices; the caller resolves names
// (target names or canonical keys) before building one.
//   touch  2 joints keep their reference contact: distance = the reference's at each frame
//          (distance = nullopt), or a given number (0 = the seed: both at one point). They
//          meet around the midpoint of the two unconstrained target joints, or at the
//          mapped reference contact point (meet_at_reference, the seed's q^{j_ic}).
//   pin    1 joint at a world point (target world).
//   plant  1 foot joint holds one world point for its whole span (no foot skating).
//   floor  1 joint stays above the ground plane (one-sided).
// Weights are relative (multiplied by the solver's lambda). Spans ramp in and out over
// blend_frames outside [first, last] (see clip_constraints.h).

#include <optional>
#include <string>
#include <vector>

#include "engine/core/status.h"
#include "engine/core/types.h"

namespace motionmill {

class Skeleton;

enum class ConstraintType { kTouch, kPin, kPlant, kFloor };

// "touch", "pin", "plant", "floor".
const char* constraint_type_name(ConstraintType type);
// Inverse of constraint_type_name; nullopt for anything else.
std::optional<ConstraintType> constraint_type_from_name(const std::string& name);

struct Constraint {
  ConstraintType type = ConstraintType::kPin;
  std::vector<JointIndex> joints;  // touch: 2, others: 1
  long long first = 0, last = 0;   // inclusive frame span
  double weight = 1000.0;          // >= 0, finite
  bool meet_at_reference = false;  // touch: meet at the mapped reference contact point
  std::optional<double> distance;  // touch: nullopt = reference distance per frame; >= 0
  Vec3 point = Vec3::Zero();       // pin: world point (target world)
  bool detected = false;           // from automatic detection (else explicit config)
};

// Checks one constraint against a target skeleton and clip length: joint count for the
// type, joints in range (and distinct for touch), 0 <= first <= last < num_frames,
// finite weight >= 0, finite distance >= 0, finite point. The message names the
// constraint (`index`, type and joint names) and what was expected.
Status validate_constraint(const Constraint& constraint, int index, const Skeleton& target,
                           long long num_frames);

// "touch LeftHand+RightHand frames [120, 135]" for messages and reports.
std::string describe_constraint(const Constraint& constraint, const Skeleton& target);

}  // namespace motionmill
