#pragma once
// Size measurements of a skeleton's rest pose, used to derive scale-free thresholds and
// the root-translation scale between two bodies.

#include "engine/skeleton/skeleton.h"

namespace motionmill {

// Rest-pose positions of every joint followed by every end site.
std::vector<Vec3> rest_points_with_end_sites(const Skeleton& skeleton);

// The pelvis: walking down from the root through single-child joints, the first joint
// with two or more children (the root itself for most rigs; Hips below a static root).
JointIndex pelvis_joint(const Skeleton& skeleton);

// Extent of the rest pose (joints and end sites) along the skeleton's up axis.
double skeleton_height(const Skeleton& skeleton);
// Largest extent of the rest pose along any axis: a size that does not need the up axis.
double skeleton_size(const Skeleton& skeleton);

// Leg length: height of the pelvis above the lowest rest point along the up axis. When
// the rest pose is not standing (that height is ~0) it falls back to the longest chain
// of bone lengths below the pelvis.
double leg_length(const Skeleton& skeleton);

// Up axis guessed from the rest pose: the legs are the two longest, nearly parallel
// chains below the pelvis; up is the axis most opposite to them. `sign` is +1 when up
// points along the positive axis.
struct UpAxisGuess {
  Axis axis = Axis::kY;
  int sign = 1;
  bool confident = false;  // false: no leg pair found, the largest extent was used
};
UpAxisGuess guess_up_axis(const Skeleton& skeleton);

}  // namespace motionmill
