#pragma once
// Up axis of a BVH clip: the world axis the body stands along while it moves.
//
// guess_up_axis() (engine/skeleton/measure.h) looks at one standing pose. A BVH's rest pose
// (all rotations identity) is not always one: some exporters keep bone-local OFFSETs and put
// the whole posture in the rotations (rokoko60_*: the rest pose lies along +X), others stand the
// rest pose along Y and rotate the root so that the motion stands along Z (edge_pybvh_test3_*).
// So this asks guess_up_axis() about the posed skeleton of up to `max_samples` frames spread
// over the clip (the world positions of each frame taken as a rest pose) and takes a vote:
// a confident guess counts 2, a fallback guess (largest extent) 1; a tie or a clip without
// frames is decided by the rest pose.

#include "engine/motion/motion.h"
#include "engine/skeleton/measure.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill::io {

// `motion` must match `skeleton` (sizes as validate_motion checks them).
UpAxisGuess guess_clip_up_axis(const Skeleton& skeleton, const Motion& motion, int max_samples = 7);

}  // namespace motionmill::io
