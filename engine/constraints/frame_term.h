#pragma once
// FrameTerm: one residual of one frame, in the form the solver consumes. Constraint
// types reduce to two kinds once their targets are computed (clip_constraints.h):
//   kPoint  e = x_joint - target                         (3 rows; touch, pin, plant)
//   kAbove  e = max(0, level - normal . x_joint)          (1 row, one-sided; floor)
// x_joint is the joint's world position in the target world.

#include <cstdint>

#include "engine/constraints/constraint.h"
#include "engine/core/types.h"

namespace motionmill {

enum class TermKind : std::uint8_t { kPoint, kAbove };

struct FrameTerm {
  TermKind kind = TermKind::kPoint;
  ConstraintType type = ConstraintType::kPin;  // the constraint it came from (for reports)
  JointIndex joint = 0;
  int constraint = 0;                // index into ClipConstraints::constraints()
  Vec3 target = Vec3::Zero();        // kPoint: world target (already blended by the ramp)
  Vec3 normal = Vec3::UnitY();       // kAbove: unit up direction
  double level = 0;                  // kAbove: minimum of normal . x
  double weight = 0;                 // constraint weight * ramp, > 0
  double ramp = 1;                   // ease factor in (0, 1]; 1 inside the span
  // Highest ancestor the solver may rotate for this term (kNoParent = every strict
  // ancestor). Foot plants and floors use the leg only (hip joint down): turning the
  // pelvis to move one foot would swing the other foot and the whole upper body.
  JointIndex chain_root = kNoParent;
};

// Rows a term contributes to the solver's residual vector.
inline int term_rows(const FrameTerm& term) { return term.kind == TermKind::kPoint ? 3 : 1; }

}  // namespace motionmill
