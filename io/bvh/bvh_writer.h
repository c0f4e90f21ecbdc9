#pragma once
// BVH writer: Skeleton + Motion -> BVH text that this reader, Blender's importer and three.js's
// BVHLoader all read as the same motion (DESIGN §10, BVH semantics).
//
// Layout written:
//   - joints in depth-first order from the root (a BVH's only order); MOTION rows follow it,
//     so a skeleton whose indices are not depth-first comes back with other indices (same
//     names, same poses);
//   - a joint with position channels gets OFFSET 0 0 0 and its whole local translation in
//     Xposition Yposition Zposition (a reader that replaces the OFFSET and one that adds to it
//     agree). Position channels go on: every joint with positions_on_all_joints; else joints
//     whose `channels` entry has position channels, and any joint whose translation differs
//     from its offset in some frame (the root's root_translations, others' joint_translations);
//   - rotation channels go on every joint unless its `channels` entry has none and its
//     rotation is identity in every frame (such joints keep 0 channels); order: options'
//     rotation_order, else the joint's `channels` order, else ZXY. Angles in degrees.
//   - End Sites are written back; joints without one get none.
//   - "Frame Time:" is a double t with 1 / t == motion.fps exactly (the shortest such t near
//     1 / fps), so a read-write-read cycle gives back the frame time as read.
// Numbers: OFFSETs and End Sites are written exactly (shortest round-trip form); motion values
// with `significant_digits` (<= 0: shortest exact form). 10 digits keep a read-write-read cycle
// within 1e-6 x skeleton height on every joint position.
//
// `channels` is empty or has one entry per skeleton joint (any other size is ignored).
// format_bvh expects a motion that passes validate_motion() for the skeleton and returns "" if
// the sizes do not match; write_bvh checks that and returns the Status instead.

#include <optional>
#include <span>
#include <string>

#include "engine/core/status.h"
#include "engine/math/euler.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"
#include "io/bvh/bvh_channels.h"

namespace motionmill::io {

struct BvhWriteOptions {
  std::optional<EulerOrder> rotation_order;  // nullopt: each joint's order as read (channels), else ZXY
  bool positions_on_all_joints = false;      // write 6 channels on every joint
  int significant_digits = 10;               // enough for the 1e-6 x height round trip
};

std::string format_bvh(const Skeleton& skeleton, const Motion& motion, std::span<const BvhJointChannels> channels,
                       const BvhWriteOptions& options = {});

// Writes format_bvh() through io/common/text_file.h write_file_atomic (old file or whole new
// one, never half). Rejects a motion that fails validate_motion and a channels span of the
// wrong size.
Status write_bvh(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                 std::span<const BvhJointChannels> channels, const BvhWriteOptions& options = {});

// The "Frame Time:" value format_bvh writes for `fps`.
double bvh_frame_time_for_fps(double fps);

}  // namespace motionmill::io
