#pragma once
// A positions file's rotations recovered standing up (Algorithm 1 on file input).
//
// Positions files carry no up axis and datasets differ: Human3.6M and AMASS are Z up, a
// pose estimator's camera frame is Y down, and a topology file's up_axis describes its own
// offsets, not the clip. So the clip's up is guessed from its poses as a BVH's is
// (guess_clip_up_axis, io/bvh/bvh_up_axis.h: the legs' direction in frames spread through
// the clip). A confident guess becomes the skeleton's up axis; a clip whose up points down
// that axis is first turned a half turn about the next axis, so that its neutral pose
// stands and aligns with a standing target (a minimal rotation between opposite vectors
// is undefined). Without a confident guess the topology's up axis is kept. A `forced` up
// (the job's source.up_axis) replaces the guess: for clips the legs mislead (a handstand,
// a crawl).
//
// Bone lengths are each bone's median over the clip (RecoverOptions::median_lengths).

#include <optional>
#include <vector>

#include "engine/core/result.h"
#include "engine/recover/recover.h"
#include "engine/skeleton/measure.h"

namespace motionmill::io {

// `positions`: frame-major [frames x joints] world positions (turned in place when needed).
// The result's skeleton has the clip's up axis.
Result<RecoveredMotion> recover_upright(const SkeletonDesc& topology, std::vector<Vec3>& positions, double fps,
                                       const std::optional<UpAxisGuess>& forced = std::nullopt);

}  // namespace motionmill::io
