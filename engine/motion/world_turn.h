#pragma once
// A clip's world turned by a rotation R: every rest and posed position becomes R times
// the original. Offsets, end sites, root and joint translations are turned and every local
// rotation is conjugated (L -> R L R^-1): then G'_j = R G_j R^-1 and
// x'_j = x'_parent + G'_parent R o_j = R x_j. Used to stand up a source whose up points
// down its axis (a camera frame's Y down): the half turn puts its rest pose upright too, so
// it aligns with a standing target bone by bone.

#include "engine/core/result.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

// The half turn about the axis after `up` (x -> y -> z -> x): negates `up` and the axis
// before it, keeps the third; a proper rotation (no mirror).
Quat half_turn_after(Axis up);

Result<Skeleton> turn_skeleton(const Skeleton& skeleton, const Quat& turn);
void turn_motion(Motion& motion, const Quat& turn);

}  // namespace motionmill
