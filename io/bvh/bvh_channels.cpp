#include "io/bvh/bvh_channels.h"

#include <algorithm>
#include <array>

namespace motionmill::io {

namespace {
constexpr std::array<const char*, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                      "Xrotation", "Yrotation", "Zrotation"};

bool equals_ascii_nocase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}
}  // namespace

std::optional<BvhChannel> bvh_channel_from_string(std::string_view name) {
  for (size_t i = 0; i < kChannelNames.size(); ++i) {
    if (equals_ascii_nocase(name, kChannelNames[i])) return static_cast<BvhChannel>(i);
  }
  return std::nullopt;
}

const char* bvh_channel_name(BvhChannel channel) { return kChannelNames[static_cast<size_t>(channel)]; }

bool BvhJointChannels::has_position() const {
  return std::any_of(channels.begin(), channels.end(), [](BvhChannel c) { return is_position_channel(c); });
}

bool BvhJointChannels::has_rotation() const {
  return std::any_of(channels.begin(), channels.end(), [](BvhChannel c) { return !is_position_channel(c); });
}

BvhJointChannels make_bvh_channels(EulerOrder rotation_order, bool with_position) {
  BvhJointChannels out;
  out.rotation_order = rotation_order;
  if (with_position) out.channels = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
  const EulerAxes axes = euler_axes(rotation_order);
  for (int axis : {axes.first, axes.second, axes.third})
    out.channels.push_back(static_cast<BvhChannel>(3 + axis));
  return out;
}

}  // namespace motionmill::io
