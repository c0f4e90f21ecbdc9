#pragma once
// Algorithm 1 (DESIGN §1): joint rotations recovered from joint positions, in closed form.
//
// Input: a topology (names and parents) and world positions of every joint for F frames,
// frame-major (entry f * J + j, the topology's joint order). The neutral pose is the rest
// pose of the result: offsets o_j = n_j - n_parent (the root's offset is its neutral world
// position), so recovered rotations are relative to it. The topology's offsets serve only
// its end sites (tips no keypoint marks): each is turned from the topology's bone onto the
// neutral bone and scaled by their length ratio, so it keeps its place on the body in any
// unit and up axis.
// Per frame, top-down, global rotations G_j:
//   - two or more children: weighted Kabsch from the neutral child vectors to the posed
//     child vectors (weights = neutral bone lengths);
//   - one child: G_parent followed by the minimal swing taking G_parent * o_child to the
//     posed bone (no invented twist);
//   - a leaf: G_parent.
// Local L_j = G_parent^-1 G_j; root translation = root position. FK of the result
// reproduces rigid input exactly (to rounding). Bone lengths of non-rigid input (noisy
// keypoints) are not enforced: the result is rigid with the neutral lengths and
// `bone_length_variation` says how far the input was from that.
//
// Rejected (Status naming frame and joint): a position count that is not a multiple of J,
// neutral_positions of a size other than J, a non-finite position (input or neutral),
// fps not positive and finite, a zero-length neutral bone (two joints at one point; both
// are named) unless RecoverOptions::allow_coincident_joints. Zero frames is valid (an
// empty motion; offsets from the neutral when given, otherwise from the topology).

#include <span>
#include <vector>

#include "engine/core/result.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct RecoverOptions {
  // [J] world positions of the neutral pose; empty = the first frame.
  std::span<const Vec3> neutral_positions;
  // Accept zero-length neutral bones (e.g. CMU's LHipJoint at the Hips): such a bone
  // carries no direction, so it gets weight 0 in its parent's fit, and a joint whose only
  // child coincides with it inherits its parent's rotation.
  bool allow_coincident_joints = false;
  // Each neutral bone keeps its direction but takes its median length over the clip (up
  // to 1025 evenly spaced frames): keypoints from capture or pose estimation are noisy,
  // and one noisy neutral frame would otherwise set every bone's length for the whole
  // clip (and with them the leg length that scales the root). Rigid input is unchanged.
  bool median_lengths = false;
  // Without neutral_positions: the neutral is frame 0 unless its worst bone is more than
  // 10% off its median length and three times as far off as a frame's worst bone typically
  // is (a glitched first frame: a keypoint missing as (0, 0, 0), a tracker still locking
  // on), then the frame (of up to 1025 spread ones) whose worst bone is closest to its median.
  bool typical_neutral_frame = false;
};

struct RecoveredMotion {
  Skeleton skeleton;  // the topology with offsets from the neutral pose
  Motion motion;      // local rotations and root translations (no joint translations)
  // [J]: max over frames of |len_f - len_0| / len_0 of the bone ending at j (len_0 the
  // neutral length, or the median with median_lengths); 0 for the root and for
  // zero-length neutral bones.
  std::vector<double> bone_length_variation;
  long long neutral_frame = 0;  // the frame that is the neutral pose (-1: neutral_positions)
};

Result<RecoveredMotion> recover_rotations(const SkeletonDesc& topology, std::span<const Vec3> positions,
                                          double fps, const RecoverOptions& options = {});

}  // namespace motionmill
