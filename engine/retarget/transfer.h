#pragma once
// Transfer (DESIGN §3): reference motion -> target motion, frame by frame, with a plan.
//
// Rotations ("bone_direction"): for a mapped target joint k with reference joint r,
//   G^_k = (G_r N_r^-1) P^_k   (all in target world: G_r is rotated by world_from_reference),
// unmapped target joints keep their retarget-pose local rotation P^_parent^-1 P^_k, and
// local R^_k = G^_parent^-1 G^_k. ("none": R^_k = the local rotation of r, identity for
// unmapped joints; the root's is rotated into the target world. It is exact only when
// both rest poses have the same shape, offsets expressed alike: the seed's case.)
// Translations: a translated target joint (RetargetPlan::target_translated) is placed at
// its reference joint's world position (target world) through the root mode, about the
// origin o = (the first-frame horizontal position of the reference pelvis, the floor):
//   copy: x; leg_ratio: o + s .* (x - o) with s = stride_ratio along the two horizontal
//   axes and leg_ratio along up; axis scale: o + s .* (x - o).
// A translated joint below another translated, mapped one a (a 6-channel rig's) is placed
// from a by the shape scale (RootMap), x = x^_a + shape(x_k - x_a): only the body's place
// travels by the stride. Its local translation is G^_parent^-1 (x^_k - x^_parent) (the
// root's: its world position). An unmapped root stays at its rest offset. Every other bone is rigid with
// its offset. Output quaternions are unit with w >= 0.
//
// Threads: transfer writes only frames [range) of out_target and reads only const data,
// so disjoint ranges may run in parallel; a frame's result does not depend on the range.
// The per-frame loop does not allocate (scratch is sized once per call).

#include "engine/core/status.h"
#include "engine/kinematics/fk.h"
#include "engine/motion/motion.h"
#include "engine/retarget/plan.h"

namespace motionmill {

// Clip-level ground, in target world.
struct ClipGround {
  double reference_floor = 0;  // the reference's floor height along the target's up axis
};

// The root mode as a map of reference world points into target world: what translated
// joints get, and what constraint targets taken from the reference need. leg_ratio and
// axis scales scale about the world origin, the floor with everything else, and a
// reference in centimetres maps onto a target in metres as a whole (a map about the
// reference's first-frame pelvis kept that point, and the floor, in the reference's
// units: a metre body started 100 m away). leg_ratio scales heights above the floor by the
// leg ratio and horizontal travel by the stride ratio (RetargetPlan::stride_ratio).
// `shape_scale` sizes the reference's shapes for the target: distances, reaches and a
// joint's place relative to the body (leg_ratio on every axis in that mode, so a clap's
// distance or a leg's reach keeps its proportions; the axis scale or 1 otherwise).
struct RootMap {
  Quat world_from_reference = Quat::Identity();
  Vec3 scale = Vec3::Ones();
  Vec3 shape_scale = Vec3::Ones();
  bool copy = true;            // copy mode: only the up-axis rotation (bit-exact)
  double target_floor = 0;     // the reference's floor, mapped: where the target stands
  Vec3 apply(const Vec3& reference_point) const {
    const Vec3 x = world_from_reference * reference_point;
    return copy ? x : Vec3(scale.cwiseProduct(x));
  }
  Vec3 apply_shape(const Vec3& reference_point) const {
    const Vec3 x = world_from_reference * reference_point;
    return copy ? x : Vec3(shape_scale.cwiseProduct(x));
  }
  // Both maps are one (bit for bit): every translated joint is placed by apply.
  bool uniform() const { return copy || scale == shape_scale; }
  // Per axis, where apply places a point over where apply_shape puts it
  // (ConstraintContext::reference_placement).
  Vec3 placement() const { return uniform() ? Vec3(Vec3::Ones()) : Vec3(scale.cwiseQuotient(shape_scale)); }
};
RootMap make_root_map(const RetargetPlan& plan, const ClipGround& ground);

// The floor: a low percentile (2nd) of the per-frame lowest joint / end-site height of the
// reference (robust to a few bad frames). Zero frames: the default. Sizes are not checked here
// (transfer checks them).
ClipGround estimate_ground(const RetargetPlan& plan, const Motion& reference, const Poses& reference_poses);

// estimate_ground in two steps, for a caller that makes the reference's poses one frame
// block at a time and measures each block while it is in cache: frame_lowest_points writes
// the lowest height of each frame of `range` to lowest[f - range.first]; ground_from_lowest
// takes all frames' values. The same ClipGround as estimate_ground, bit for bit.
void frame_lowest_points(const RetargetPlan& plan, const Poses& reference_poses, FrameRange range,
                         std::span<double> lowest);
ClipGround ground_from_lowest(std::vector<double> lowest);

// Rejects (kInvalidArgument): a plan without skeletons, a reference motion or poses whose
// sizes do not match plan.reference, an out_target not sized for the whole clip on
// plan.target (frames, joints, rotations), an out_target without joint_translations when
// a non-root target joint is translated (use make_target_motion), a range outside the clip.
// With bone_direction alignment the reference's local rotations are not read (its poses
// carry them): they may be empty, released once reference_poses are computed.
Status transfer(const RetargetPlan& plan, const Motion& reference, const Poses& reference_poses,
                const ClipGround& ground, FrameRange range, Motion& out_target);

}  // namespace motionmill
