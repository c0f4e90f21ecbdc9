#include "engine/rig/rig_inference.h"

#include <algorithm>
#include <array>
#include <string_view>
#include <vector>

#include "engine/rig/humanoid_inference.h"
#include "engine/rig/mapping.h"

namespace motionmill {

namespace {
// The keys without which a humanoid cannot be paired or scaled by group: a preset that
// lists them and names them all describes this skeleton, not just shares a few names.
constexpr std::array<std::string_view, 14> kBodyKeys = {
    "Hips",          "Head",         "LeftUpperLeg",  "LeftLowerLeg",  "LeftFoot",
    "RightUpperLeg", "RightLowerLeg", "RightFoot",    "LeftUpperArm",  "LeftLowerArm",
    "LeftHand",      "RightUpperArm", "RightLowerArm", "RightHand"};
constexpr int kMinBodyKeys = 8;

bool is_body_key(std::string_view key) {
  return std::find(kBodyKeys.begin(), kBodyKeys.end(), key) != kBodyKeys.end();
}

// The preset's entries that name a joint, or nothing when a listed body key names none.
std::optional<InferredRig> fit(const Skeleton& skeleton, const Rig& preset) {
  InferredRig out;
  out.rig.name = preset.name;
  out.rig.up_axis = skeleton.up_axis();
  out.listed = static_cast<int>(preset.map.size());
  std::vector<bool> taken(static_cast<size_t>(skeleton.num_joints()), false);
  int body_keys = 0;
  for (const auto& [key, joint_name] : preset.map) {
    const bool body = is_body_key(key);
    body_keys += body ? 1 : 0;
    const std::vector<JointIndex> found = rig_entry_joints(skeleton, joint_name);
    const bool names_one = found.size() == 1 && !taken[static_cast<size_t>(found[0])];
    if (!names_one) {
      if (body) return std::nullopt;
      continue;
    }
    taken[static_cast<size_t>(found[0])] = true;
    out.rig.map.emplace_back(key, skeleton.joint_name(found[0]));
  }
  if (body_keys < kMinBodyKeys) return std::nullopt;
  out.matched = static_cast<int>(out.rig.map.size());
  return out;
}
}  // namespace

std::string InferredRig::describe() const {
  if (from_hierarchy) return "humanoid (" + std::to_string(matched) + " joints named from the hierarchy, no preset fits)";
  return rig.name + " (" + std::to_string(matched) + " of " + std::to_string(listed) + " entries)";
}

std::optional<InferredRig> infer_preset(const Skeleton& skeleton, std::span<const Rig> known) {
  std::optional<InferredRig> best;
  for (const Rig& preset : known) {
    std::optional<InferredRig> candidate = fit(skeleton, preset);
    if (candidate && (!best || candidate->matched > best->matched)) best = std::move(candidate);
  }
  return best;
}

std::optional<InferredRig> infer_rig(const Skeleton& skeleton, std::span<const Rig> known) {
  if (std::optional<InferredRig> preset = infer_preset(skeleton, known)) return preset;
  std::optional<Rig> humanoid = infer_humanoid_rig(skeleton);
  if (!humanoid) return std::nullopt;
  const int entries = static_cast<int>(humanoid->map.size());
  return InferredRig{std::move(*humanoid), entries, entries, true};
}

}  // namespace motionmill
