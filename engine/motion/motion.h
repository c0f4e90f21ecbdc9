#pragma once
// Motion: a skeleton's animation, frame-major. Sizes (F frames, J joints):
//   root_translations  [F]      world position of the root joint
//   local_rotations    [F * J]  rotation of joint j in its parent's frame, at f * J + j
//   joint_translations [F * J]  or empty: local translation of every joint, used in place
//                               of its offset when present (joints whose translation is
//                               animated, e.g. a moving Hips under a static root). Entries
//                               of joints that are not animated equal their offset.
//   translation_animated [J]    1 where joint_translations carry per-frame motion
// Invariants are checked by validate_motion(), the io -> engine boundary check.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/large_array.h"
#include "engine/core/result.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct Motion {
  double fps = 30.0;
  int num_joints = 0;
  // [F], [F * J], [F * J] or empty: huge-page backed for long clips (engine/core/large_array.h).
  LargeVector<Vec3> root_translations;
  LargeVector<Quat> local_rotations;
  LargeVector<Vec3> joint_translations;
  std::vector<std::uint8_t> translation_animated;

  long long num_frames() const { return static_cast<long long>(root_translations.size()); }
  bool has_joint_translations() const { return !joint_translations.empty(); }

  Quat& rotation(long long frame, JointIndex j) {
    return local_rotations[static_cast<size_t>(frame * num_joints + j)];
  }
  const Quat& rotation(long long frame, JointIndex j) const {
    return local_rotations[static_cast<size_t>(frame * num_joints + j)];
  }
  std::span<const Quat> frame_rotations(long long frame) const {
    return std::span<const Quat>(local_rotations).subspan(static_cast<size_t>(frame * num_joints),
                                                          static_cast<size_t>(num_joints));
  }
  std::span<Quat> frame_rotations(long long frame) {
    return std::span<Quat>(local_rotations).subspan(static_cast<size_t>(frame * num_joints),
                                                    static_cast<size_t>(num_joints));
  }
  // Local translations of one frame, or an empty span when there are none.
  std::span<const Vec3> frame_translations(long long frame) const {
    if (joint_translations.empty()) return {};
    return std::span<const Vec3>(joint_translations)
        .subspan(static_cast<size_t>(frame * num_joints), static_cast<size_t>(num_joints));
  }
};

// A motion of `num_frames` frames in the rest pose (identity rotations, root at its offset).
Motion make_rest_motion(const Skeleton& skeleton, long long num_frames, double fps);

// Checks sizes against the skeleton, finite values, unit quaternions (|q| within 1e-6;
// the worst offender is named: frame, joint, value) and fps > 0.
Status validate_motion(const Skeleton& skeleton, const Motion& motion);

// Frames [range) as a new motion (for sharding and tests).
Motion slice_motion(const Motion& motion, FrameRange range);

// Up to `max_samples` frames of a `num_frames` clip, evenly spread from the first to the
// last, in order (every frame of a shorter clip): the frames clip-wide measures sample.
std::vector<long long> spread_frames(long long num_frames, long long max_samples);

// The q-quantile (q in [0, 1]: the element at index floor(q * n) of the n sorted values)
// of the second differences' sizes |x(f+1) - 2 x(f) + x(f-1)| along a joint's path: where
// the joint stands still they are the capture's noise alone. 0 for a path under 3 points.
double second_difference_quantile(std::span<const Vec3> path, double q);

}  // namespace motionmill
