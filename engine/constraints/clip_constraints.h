#pragma once
// ClipConstraints: the constraint targets of one clip, computed once (cheap), after which
// every frame can be solved on its own (DESIGN §4, Algorithm 3).
//
// Targets (target world):
//   touch  each joint to its own point: m +- (d/2) * u, where m is the midpoint of the two
//          UNCONSTRAINED target joints (or, with meet_at_reference, the midpoint of the two
//          mapped reference joints), d the reference distance at that frame as the root
//          mode maps it (x leg ratio; unscaled without mapped positions) (or the given
//          distance), u the unconstrained joint-to-joint direction (the mapped reference
//          direction when the unconstrained joints coincide).
//   pin    the given point.
//   plant  one point for the whole span (the anchor), in the target's own proportions:
//          the mean unconstrained position over [first, last], its vertical component raised
//          to at least floor_height + the joint's rest clearance (its rest height above the
//          skeleton's lowest rest point, end sites included; in the context's standing pose
//          when it has one). Not forced down to exactly
//          floor + clearance: that is unreachable when the capture's stance holds the joint
//          higher than the rest pose does (a straight leg cannot push the ankle lower), and
//          on a sloped capture floor.
//          Foot pairs: when a plant's joint is the parent of another plant's joint (ankle
//          and toe of one foot) and their spans overlap, both are held together during the
//          overlap, so their anchors must be one rigid foot pose: the pair of points at the
//          bone's length apart closest (least squares) to the two means, i.e. both means'
//          midpoint +- (length / 2) along the mean-to-mean direction, then lifted together
//          (same vertical shift for both) until neither is below its floor level. Without
//          this the two anchors disagree with the bone length and no pose satisfies both
//          (the hard solve never converges and the foot pops between frames). A plant is
//          paired at most once (the first overlapping partner in list order). Over the
//          union of a pair's spans both joints get a term on every frame: the one whose
//          ramp factor is larger leads (its own target), the other is placed at exactly the
//          bone's length from it, its direction blended from the transfer's to the anchors'
//          by its own ramp factor. So the foot is rigid on every frame (ramps included),
//          each joint holds its anchor over its own span, and while only one joint is down
//          (heel strike, heel off) the foot keeps the transfer's orientation.
//          Reach: an anchor (a pair: both, moved together) is then shifted, by alternating
//          projections, until on every frame of its span it is within the leg's reach of
//          the unconstrained hip joint (two bones above the ankle; for a toe plus the foot
//          bone): at most 99.5% of the leg's length, or the transfer's own extension at
//          that frame when that is larger but short of dead straight (1 - 1e-6 of the
//          length). Ramp frames are not checked (a known gap: hard mode can fail there).
//          Plant and floor terms of foot joints move the leg only (FrameTerm::chain_root =
//          that hip joint): turning the pelvis to place one foot swings the other foot.
//          Detected plants (Constraint::detected) first lose the frames at their ends where
//          the reference's foot leaves or arrives: while the mapped reference joint there
//          stands over 1% of its leg's reach (or twice its frame-to-frame noise) above the
//          span's median height, or the span's mean is that far out of the reference leg's
//          reach at the frame or on its ramp. A span keeps at least half its frames;
//          constraints() holds the spans as enforced.
//          Touch terms, once the clip has foot terms, turn the joints below the pelvis (the
//          lowest joint above every foot joint) only: a pelvis turned for a hand contact
//          swings a free foot, which its plant's ramp then pulls back in one frame.
//   floor  up . x >= floor_height + rest clearance of the joint.
// Ramps: a span [first, last] has full weight inside; for d = 1..B frames outside it, with
// B = max(blend_frames, round(blend_seconds * fps)) (so a 120 fps clip eases in over as
// much time as a 30 fps one), the ease factor is s = smoothstep(1 - d / (B + 1)), the term's
// weight is weight * s and a point target is blended from the unconstrained position:
// x_unconstrained + s * (target - x_unconstrained), so neither soft nor hard mode pops.
// The targets of neighbouring frames therefore change smoothly: the anchor is constant
// over the span and the ramp is C1 in time.
// Frames outside every span and ramp have no terms (the solver leaves them untouched).
// Overlapping constraints simply add terms.
//
// build() rejects (Status naming the constraint): invalid constraints (validate_constraint),
// missing or short context spans, a touch with reference distance / meet point whose
// joints are unmapped, blend_frames < 0, blend_seconds < 0 or not finite, fps <= 0.
// Thread-safety: const after build; share freely.

#include <span>
#include <vector>

#include "engine/constraints/constraint.h"
#include "engine/constraints/frame_term.h"
#include "engine/core/large_array.h"
#include "engine/core/result.h"
#include "engine/kinematics/fk.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct ConstraintContext {
  const Skeleton* target = nullptr;
  const Poses* unconstrained_target = nullptr;      // FK of the transfer (target world), [F * J_target]
  const Poses* reference = nullptr;                 // reference FK in its own world, [F * J_ref]
  std::span<const JointIndex> reference_of_target;  // [J_target], kNoParent = unmapped
  // [F * J_ref] the reference in the target world, sized by the root map's shape scale
  // (RootMap::apply_shape), or empty.
  std::span<const Vec3> reference_mapped_positions;
  // Per target-world axis, where the root map places a point over where the shape map
  // puts it (RootMap::scale / shape_scale): a touch meeting at the reference's midpoint
  // meets where the body travelled to.
  Vec3 reference_placement = Vec3::Ones();
  // [J_target] global rotations of the target standing (target world), whose heights give
  // the clearances (pose_clearances), or empty: the rest pose's (rest_clearances). For a
  // target whose rest pose lies along +X (LAFAN1's), where rest heights say nothing of
  // how high an ankle stands (RetargetPlan::target_standing_rotations).
  std::span<const Quat> standing_rotations;
  double floor_height = 0;
  Axis up_axis = Axis::kY;
  int blend_frames = 5;
  double blend_seconds = 0.1;  // ramp at least this long (>= 0; 0 = blend_frames only)
  double fps = 30;
};

// Ramp length in frames: max(blend_frames, round(blend_seconds * fps)).
int effective_blend_frames(int blend_frames, double blend_seconds, double fps);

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
  // The ramp length used (effective_blend_frames of the context).
  int blend_frames() const { return blend_frames_; }
  // Anchor of constraint `index` when it is a plant (the point its span holds), else zero.
  const Vec3& plant_anchor(int index) const { return anchors_[static_cast<size_t>(index)]; }

 private:
  std::vector<Constraint> constraints_;
  std::vector<size_t> frame_begin_{0};  // CSR: terms of frame f are terms_[b_f, b_{f+1})
  LargeVector<FrameTerm> terms_;  // a recycled mapping: ~2 MB per 5000 walking frames
  std::vector<Vec3> anchors_;  // [constraints]: plant anchors (zero for other types)
  int max_rows_ = 0;
  int blend_frames_ = 0;
  Axis up_axis_ = Axis::kY;
  double floor_height_ = 0;
};

// Height of every joint's rest position above the skeleton's lowest rest point (joints
// and end sites) along `up`: the clearance a planted / floored joint keeps.
std::vector<double> rest_clearances(const Skeleton& skeleton, Axis up);
// The same in the pose of `global_rotations` [J] (the root at its offset).
std::vector<double> pose_clearances(const Skeleton& skeleton, std::span<const Quat> global_rotations, Axis up);

}  // namespace motionmill
