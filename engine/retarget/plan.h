#pragma once
// RetargetPlan: everything about a (reference skeleton, target skeleton) pair that does
// not change from frame to frame (DESIGN §3): the joint mapping, the up-axis change, the
// reference neutral, the target's retarget pose, which target joints are translated and
// the leg-length ratio. Built once, const afterwards, shared by threads.
//
// Retarget pose P^ (rest alignment "bone_direction"): top-down over target joints k,
//   - k mapped, with mapped "children" D (the mapped joints whose nearest mapped ancestor
//     is k, possibly through unmapped joints): the world rotation making each target bone
//     k -> d (its rest vector, rotated) point like the reference neutral bone ref(k) ->
//     ref(d) (which may be several reference bones long): Kabsch (weights = target rest
//     lengths) for |D| >= 2, P^_parent followed by the minimal swing for |D| = 1,
//     P^_parent for |D| = 0;
//   - k unmapped: P^_parent (it keeps its rest shape relative to its parent).
// Zero-length bones on either side carry no direction and are left out of the fits.
//
// Chains through unmapped reference joints (CMU's Neck1 between Neck and Head; a spine
// with more joints than the target's): when a mapped target joint k has exactly one mapped
// child d and ref(d) lies below ref(k) but is not its child, the rotations of the reference
// joints in between would be lost (Neck1's turn moved no target bone: 10-14 degrees at
// the head). transfer then swings G^_k per frame, the minimal rotation, so that the bone
// k -> d points along the posed reference chain ref(k) -> ref(d), as Algorithm 1 does for a
// one-child joint; k keeps ref(k)'s twist about that bone.
// With rest alignment "none" P^ is identity (the seed: local rotations are copied).
//
// Up axis: the reference world is rotated into the target's by the minimal rotation
// taking the reference up axis to the target's (Y-up -> Z-up: a quarter turn about +x).
//
// Rejected by build_plan (kInvalidArgument / kBadStructure): skeletons without joints, a
// mapping whose sizes do not match the target or that names reference joints out of
// range, a non-finite or non-positive root axis scale, reference_neutral_first_frame
// without a reference motion of >= 1 frame on the reference skeleton, a leg ratio that
// cannot be measured (zero leg length) when the root mode is leg_ratio.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "engine/core/result.h"
#include "engine/motion/motion.h"
#include "engine/rig/mapping.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

enum class RestAlignment { kBoneDirection, kNone };

struct RootMode {
  enum class Kind { kLegRatio, kCopy, kAxisScale } kind = Kind::kLegRatio;
  // kAxisScale: factor per target-world axis (x, y, z), applied like the leg ratio: to the
  // height above the floor and to the horizontal displacement from the first frame.
  Vec3 axis_scale = Vec3::Ones();
};

struct RetargetOptions {
  RestAlignment rest_alignment = RestAlignment::kBoneDirection;
  RootMode root;
  // The reference neutral is the first frame of the reference motion (the seed's F_0)
  // instead of its rest pose.
  bool reference_neutral_first_frame = false;
  // The reference's rest pose is one of its frames (recovered from positions), not a
  // modelled rest: leg_ratio then measures the reference's legs over its motion, where
  // they stand, not on that one frame (a clip may start seated).
  bool reference_rest_is_a_frame = false;
};

struct RetargetPlan {
  const Skeleton* reference = nullptr;  // not owned; must outlive the plan
  const Skeleton* target = nullptr;     // not owned; must outlive the plan
  JointMapping mapping;
  RetargetOptions options;
  // Rotates reference world into target world (identity when both up axes agree).
  Quat world_from_reference = Quat::Identity();
  // N_r [J_ref]: reference neutral global rotations, in target world
  // (world_from_reference * neutral global rotation).
  std::vector<Quat> reference_neutral_global;
  // P^_k [J_target]: global rotations of the target's retarget pose (target world).
  std::vector<Quat> retarget_pose_global;
  // [J_target] 1 where the target joint gets a per-frame translation: the root, every
  // mapped joint without a mapped proper ancestor (the pelvis below an unmapped root), and
  // every joint whose mapped reference joint is the reference root or has an animated
  // translation in the motion given to build_plan (transfer re-derives this for the
  // motion it is given, see translated_target_joints).
  std::vector<std::uint8_t> target_translated;
  // [J_target] nearest mapped proper ancestor of each target joint (kNoParent: none).
  std::vector<JointIndex> target_mapped_ancestor;
  // [J_target] the chain swing (see the top of this file): swing_child[k] = d, or
  // kNoParent when k is not swung; swing_bone[k] = the target's rest vector k -> d, in k's
  // frame (the joints between k and d keep their rest shape relative to k).
  std::vector<JointIndex> swing_child;
  std::vector<Vec3> swing_bone;
  // Target over reference leg: leg_length of each when both rest poses stand (along the
  // up axis, or along the axis the rest stands on when that differs: a Z-up capture whose
  // rest stands along +Y), else leg_chain_length of each. Scales the root's height above the
  // floor (root mode leg_ratio), and distances taken from the reference (a touch's).
  double leg_ratio = 1;
  // Target over reference thigh + shin (thigh_shin_lengths): scales the root's horizontal
  // travel (root mode leg_ratio), since a stride follows the bones that swing, not the
  // pelvis height, which also holds the hip drop and the ankle's height. sst20's ASF-style
  // body (no hip drop, ankles at the floor) onto Mixamo: leg_ratio 1.259, this 1.053; the
  // transfer's planted feet slid 0.17 per frame with travel by leg_ratio. leg_ratio when
  // the legs cannot be measured so.
  double stride_ratio = 1;
};

Result<RetargetPlan> build_plan(const Skeleton& reference, const Skeleton& target, JointMapping mapping,
                                const RetargetOptions& options, const Motion* reference_motion);

// Thigh + shin of both legs on each body, paired through the mapping: along each target
// leg's longest chain (leg_branches), the segments between consecutive mapped joints (the
// first from the leg's nearest mapped ancestor), each measured on both bodies as the bone
// lengths along it, so that a joint only one body has in between (CMU's LHipJoint, a thigh
// twist) counts. Of each leg's segments, the adjacent pair longest on the two bodies
// together is hip-knee-ankle: a hip offset or a foot is shorter than either bone.
// nullopt when a leg has fewer than two mapped segments, a segment's reference joints are
// not one above the other, or a length is zero.
struct ThighShin {
  double target = 0;
  double reference = 0;
};
std::optional<ThighShin> thigh_shin_lengths(const Skeleton& reference, const Skeleton& target,
                                            const JointMapping& mapping);

// [J_target] the target's retarget pose (retarget_pose_global) when the target's rest pose
// does not stand (rest_pose_stands: LAFAN1's lies along +X) and that pose does (measure_stance),
// else empty: the pose whose heights say how high the target's joints stand, for the
// clearances of foot contacts (ConstraintContext::standing_rotations).
std::span<const Quat> target_standing_rotations(const RetargetPlan& plan);

// [J_target]: plan.target_translated, plus the joints whose mapped reference joint has an
// animated translation in `reference` (a motion on plan.reference).
std::vector<std::uint8_t> translated_target_joints(const RetargetPlan& plan, const Motion& reference);

// The output motion for `reference` on the target, sized for the whole clip, in the rest
// pose: make_rest_motion(target, F, reference.fps), plus joint_translations (= offsets)
// and translation_animated when a non-root target joint is translated.
Motion make_target_motion(const RetargetPlan& plan, const Motion& reference);

}  // namespace motionmill
