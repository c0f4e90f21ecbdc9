#pragma once
// BVH channel declarations: which numbers of a MOTION row belong to a joint and what they mean.
// Rotation channels are in degrees in the file and compose intrinsically in the declared order
// (CHANNELS ... Zrotation Xrotation Yrotation -> R = Rz * Rx * Ry). Position channels are the
// joint's local translation and replace its OFFSET (DESIGN §10, BVH semantics).

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "engine/math/euler.h"

namespace motionmill::io {

enum class BvhChannel : std::uint8_t { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

// "Xposition" ... "Zrotation" (ASCII case-insensitive, as readers in the wild accept); nullopt otherwise.
std::optional<BvhChannel> bvh_channel_from_string(std::string_view name);
const char* bvh_channel_name(BvhChannel channel);
inline bool is_position_channel(BvhChannel c) { return c <= BvhChannel::kZposition; }
// 0, 1, 2 for the X, Y, Z channel of either kind.
inline int channel_axis(BvhChannel c) { return static_cast<int>(c) % 3; }

struct BvhJointChannels {
  std::vector<BvhChannel> channels;  // as declared in CHANNELS, in order (each at most once)
  // Order of the rotation channels as declared. With fewer than three rotation channels the
  // missing axes follow the declared ones (their angles are zero, so they do not matter).
  EulerOrder rotation_order = EulerOrder::kZXY;

  bool has_position() const;
  bool has_rotation() const;
};

// The usual layouts: 6 channels (Xposition Yposition Zposition + rotations) or 3 rotations.
BvhJointChannels make_bvh_channels(EulerOrder rotation_order, bool with_position);

}  // namespace motionmill::io
