#pragma once
// Quality of a retargeted motion against its reference (DESIGN §1 goals): target bones
// keep their lengths, mapped bones point like the reference's, and the body stays at a
// height consistent with the root mode.
//   - max_bone_length_error: max over frames and non-translated target bones of
//     | |x_k - x_parent| - |o_k| | / |o_k| (relative; zero-length bones are skipped).
//   - direction error: for every mapped target joint k with a nearest mapped ancestor a
//     (k not translated), the angle between the target bone x^_k - x^_a and the reference
//     chain x_ref(k) - x_ref(a) (rotated into target world), in degrees. Mean and max over
//     frames and such bones, and the max per frame (the archive's per-frame series).
//   - root_height_ratio: mean height of the target pelvis above the floor / the same for
//     the reference pelvis (pelvis_joint; the root for most rigs): the reference's floor
//     estimated as in estimate_ground, the target's that floor mapped by the root mode
//     (RootMap::target_floor). 0 when the reference height is ~0.
// Angles use fast_atan2 (engine/math/fast_atan2.h: within 2 ulp of std::atan2, vectorised).
// Sizes: poses frame-major for the whole clip on their skeletons; mismatched sizes or
// frame counts give an all-zero result (the caller computed them from one clip).

#include <vector>

#include "engine/kinematics/fk.h"
#include "engine/motion/motion.h"
#include "engine/retarget/plan.h"
#include "engine/retarget/transfer.h"

namespace motionmill {

struct RetargetMetrics {
  double max_bone_length_error = 0;
  double mean_direction_error_deg = 0, max_direction_error_deg = 0;
  double root_height_ratio = 0;
  std::vector<double> max_direction_error_deg_per_frame;  // [F]
};

RetargetMetrics measure_retarget(const RetargetPlan& plan, const Poses& reference_poses, const Motion& target,
                                 const Poses& target_poses);

// The same with the clip's ground already estimated (estimate_ground(plan, reference,
// reference_poses), as transfer used it): the pipeline passes it instead of a second pass
// over the reference poses. Same result as the overload above, bit for bit. It reads the
// reference's positions only: its global rotations may already be released (empty).
RetargetMetrics measure_retarget(const RetargetPlan& plan, const Poses& reference_poses, const Motion& target,
                                 const Poses& target_poses, const ClipGround& ground);

}  // namespace motionmill
