#pragma once
// ClipConstraints: the constraint targets of one clip, computed once (cheap), after which
// every frame can be solved on its own (DESIGN §4, Algorithm 3).
//
// Targets (target world):
//   touch  each joint to its own point: m +- (d/2) * u, where m is the midpoint of the two
//          UNCONSTRAINED target joints (or, with meet_at_reference, the midpoint of the two
//          mapped reference joints), d the reference distance at that frame (or the given
//          distance), u the unconstrained joint-to-joint direction (the mapped reference
//          direction when the unconstrained joints coincide).
//   pin    the given point.
//   plant  one point for the whole span: the mean unconstrained position over [first, last],
//          its vertical component raised to at least floor_height + the joint's rest
//          clearance (its rest height above the skeleton's lowest rest point, end sites
//          included). DESIGN asks for exactly floor + clearance; that is unreachable when
//          the capture's stance holds the joint higher than the rest pose (straight leg).
//   floor  up . x >= floor_height + rest clearance of the joint.
// Ramps: a span [first, last] has full weight inside; for d = 1..blend_frames frames
// outside it the ease factor is s = smoothstep(1 - d / (blend_frames + 1)), the term's
// weight is weight * s and a point target is blended from the unconstrained position:
// x_unconstrained + s * (target - x_unconstrained), so neither soft nor hard mode pops.
// Frames outside every span and ramp have no terms (the solver leaves them untouched).
// Overlapping constraints simply add terms.
//
// build() rejects (Status naming the constraint): invalid constraints (validate_constraint),
// missing or short context spans, a touch with reference distance / meet point whose
// joints are unmapped, blend_frames < 0, fps <= 0.
// Thread-safety: const after build; share freely.

#include <span>
#include <vector>

#include "engine/constraints/constraint.h"
#include "engine/constraints/frame_term.h"
#include "engine/core/result.h"
#include "engine/kinematics/fk.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct ConstraintContext {
  const Skeleton* target = nullptr;
  const Poses* unconstrained_target = nullptr;      // FK of the transfer (target world), [F * J_target]
  const Poses* reference = nullptr;                 // reference FK in its own world, [F * J_ref]
  std::span<const JointIndex> reference_of_target;  // [J_target], kNoParent = unmapped
  std::span<const Vec3> reference_mapped_positions; // [F * J_ref] in the target world, or empty
  double floor_height = 0;
  Axis up_axis = Axis::kY;
  int blend_frames = 5;
  double fps = 30;
};

// The ease used by the ramps: smoothstep 3t^2 - 2t^3 on [0, 1] (clamped outside).
double ease_smoothstep(double t);
// Ease factor of a frame for a span with `blend_frames` ramp frames each side: 1 inside
// [first, last], in (0, 1) on the ramps, 0 beyond.
double span_ramp(long long frame, long long first, long long last, int blend_frames);

class ClipConstraints {
 public:
  ClipConstraints() = default;  // no constraints, no frames

  static Result<ClipConstraints> build(const std::vector<Constraint>& constraints,
                                       const ConstraintContext& context);

  long long num_frames() const { return static_cast<long long>(frame_begin_.size()) - 1; }
  bool active(long long frame) const { return !terms(frame).empty(); }
  std::span<const FrameTerm> terms(long long frame) const;
  std::span<const Constraint> constraints() const { return constraints_; }
  // Largest residual row count of any frame (solver workspaces are sized with it).
  int max_rows() const { return max_rows_; }
  // Frames with at least one term.
  long long num_active_frames() const;
  Axis up_axis() const { return up_axis_; }
  double floor_height() const { return floor_height_; }

 private:
  std::vector<Constraint> constraints_;
  std::vector<size_t> frame_begin_{0};  // CSR: terms of frame f are terms_[b_f, b_{f+1})
  std::vector<FrameTerm> terms_;
  int max_rows_ = 0;
  Axis up_axis_ = Axis::kY;
  double floor_height_ = 0;
};

// Height of every joint's rest position above the skeleton's lowest rest point (joints
// and end sites) along `up`: the clearance a planted / floored joint keeps.
std::vector<double> rest_clearances(const Skeleton& skeleton, Axis up);

}  // namespace motionmill
