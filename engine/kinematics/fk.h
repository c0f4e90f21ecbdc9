#pragma once
// Forward kinematics (BVH convention, DESIGN §1):
//   R_j = R_parent * L_j,   x_j = x_parent + R_parent * o_j,   root: R_0 = L_0, x_0 = t.
// o_j is the joint's offset, or its per-frame local translation when the motion has them.
// Outputs are frame-major: entry (frame - range.first) * J + j.
//
// Two implementations with one contract: a scalar reference and a batched SoA version
// (lanes = frames, padding lanes identity) that tests compare to the reference.

#include <span>
#include <vector>

#include "engine/core/status.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

// One frame. `local_translations` is empty or has J entries; outputs have J entries.
void forward_kinematics_frame(const Skeleton& skeleton, std::span<const Quat> local_rotations,
                              const Vec3& root_translation, std::span<const Vec3> local_translations,
                              std::span<Quat> out_global_rotations, std::span<Vec3> out_positions);

// Joint positions of a pose given by its global rotations [J] (a retarget pose, say): the
// root at its offset, every other joint at its parent plus the parent's rotation of its
// offset.
std::vector<Vec3> positions_of_global_pose(const Skeleton& skeleton, std::span<const Quat> global_rotations);

// Scalar reference over a frame range. Either output may be empty (not computed).
// Rejects a range outside the motion and outputs shorter than range.count * J.
Status forward_kinematics(const Skeleton& skeleton, const Motion& motion, FrameRange range,
                          std::span<Quat> out_global_rotations, std::span<Vec3> out_positions);

// Batched SoA version, same contract and results (to rounding).
Status forward_kinematics_batched(const Skeleton& skeleton, const Motion& motion, FrameRange range,
                                  std::span<Quat> out_global_rotations, std::span<Vec3> out_positions);

// Global rotations and positions of a whole motion, frame-major [F * J]. A producer that
// needs positions only may leave global_rotations empty (the pipeline's target poses).
struct Poses {
  int num_joints = 0;
  LargeVector<Quat> global_rotations;
  LargeVector<Vec3> positions;
  const Vec3& position(long long frame, JointIndex j) const {
    return positions[static_cast<size_t>(frame * num_joints + j)];
  }
  const Quat& global_rotation(long long frame, JointIndex j) const {
    return global_rotations[static_cast<size_t>(frame * num_joints + j)];
  }
};
Poses compute_poses(const Skeleton& skeleton, const Motion& motion);

}  // namespace motionmill
