#include "engine/retarget/target_scale.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "engine/rig/mapping.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

std::span<const std::string> scale_group_names() {
  static const std::vector<std::string> kGroups = {"arms", "legs", "spine", "neck", "head", "hands", "feet"};
  return kGroups;
}

namespace {

Status config_error(std::string msg, const std::string& key) {
  ErrorContext ctx;
  ctx.dataset = "target.scale." + key;
  return Status(ErrorCode::kConfig, std::move(msg), std::move(ctx));
}

// Priority of a factor assignment: a joint name wins over its group, a group over the default.
enum Priority : int { kDefault = 0, kGroup = 1, kJoint = 2 };

struct Factors {
  std::vector<double> offset;    // [J] factor of offset j (the bone ending at j); [0] unused
  std::vector<double> end_site;  // [J] factor of joint j's end site
  std::vector<int> offset_priority, end_site_priority;

  void set_offset(JointIndex j, double f, int priority) {
    const auto ju = static_cast<size_t>(j);
    if (priority < offset_priority[ju]) return;
    offset[ju] = f;
    offset_priority[ju] = priority;
  }
  void set_end_site(JointIndex j, double f, int priority) {
    const auto ju = static_cast<size_t>(j);
    if (priority < end_site_priority[ju]) return;
    end_site[ju] = f;
    end_site_priority[ju] = priority;
  }
  // The bones joint j rotates.
  void set_bones_of(const Skeleton& s, JointIndex j, double f, int priority) {
    for (JointIndex c : s.children(j)) set_offset(c, f, priority);
    set_end_site(j, f, priority);
  }
};

}  // namespace

Result<Skeleton> scale_skeleton(const Skeleton& reference, const Rig* rig, const ScaleSpec& spec) {
  const int n = reference.num_joints();
  if (n == 0) return config_error("target.scale: the reference skeleton has no joints", "");
  const auto check_factor = [](const std::string& key, double f) -> Status {
    if (f > 0.0 && std::isfinite(f)) return {};
    std::ostringstream msg;
    msg << "target.scale." << key << " = " << f << ": a factor must be positive and finite";
    return config_error(msg.str(), key);
  };
  MOTIONMILL_RETURN_IF_ERROR(check_factor("default", spec.default_factor));

  MOTIONMILL_ASSIGN_OR_RETURN(const auto keys, canonical_joints(reference, rig));
  std::unordered_map<std::string, JointIndex> joint_of_key;
  for (const auto& [key, j] : keys) joint_of_key.emplace(key, j);
  const auto key_joint = [&](const std::string& key) -> std::optional<JointIndex> {
    const auto it = joint_of_key.find(key);
    if (it == joint_of_key.end()) return std::nullopt;
    return it->second;
  };

  Factors fac;
  fac.offset.assign(static_cast<size_t>(n), spec.default_factor);
  fac.end_site.assign(static_cast<size_t>(n), spec.default_factor);
  fac.offset_priority.assign(static_cast<size_t>(n), kDefault);
  fac.end_site_priority.assign(static_cast<size_t>(n), kDefault);

  // Groups first, then joints, so that a joint wins whatever the entry order.
  std::vector<std::pair<JointIndex, double>> joint_entries;
  for (const auto& [name, factor] : spec.entries) {
    MOTIONMILL_RETURN_IF_ERROR(check_factor(name, factor));
    const auto groups = scale_group_names();
    const bool is_group = std::find(groups.begin(), groups.end(), name) != groups.end();
    const std::optional<JointIndex> as_joint = reference.find(name);
    if (is_group) {
      // Joints of the group found through canonical keys; bones_below = include descendants.
      std::vector<std::string> group_keys;
      if (name == "arms") group_keys = {"LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm"};
      if (name == "legs") group_keys = {"LeftUpperLeg", "LeftLowerLeg", "RightUpperLeg", "RightLowerLeg"};
      if (name == "neck") group_keys = {"Neck", "UpperNeck"};
      if (name == "head") group_keys = {"Head"};
      if (name == "hands") group_keys = {"LeftHand", "RightHand"};
      if (name == "feet") group_keys = {"LeftFoot", "RightFoot", "LeftToes", "RightToes"};
      const bool bones_below = name == "hands" || name == "feet";
      bool found = false;
      if (name == "spine") {
        const auto hips = key_joint("Hips"), neck = key_joint("Neck");
        if (hips && neck && *hips != *neck && reference.is_ancestor_or_self(*hips, *neck)) {
          found = true;
          for (JointIndex j = *neck; j != *hips; j = reference.parent(j)) fac.set_offset(j, factor, kGroup);
        }
      } else {
        for (const std::string& key : group_keys) {
          const auto j = key_joint(key);
          if (!j) continue;
          found = true;
          if (!bones_below) {
            fac.set_bones_of(reference, *j, factor, kGroup);
            continue;
          }
          for (JointIndex d = *j; d < n; ++d) {
            if (reference.is_ancestor_or_self(*j, d)) fac.set_bones_of(reference, d, factor, kGroup);
          }
        }
      }
      if (found) continue;
      // A skeleton may name a joint like a group ("head"): then it is that joint.
      if (as_joint) {
        joint_entries.emplace_back(*as_joint, factor);
        continue;
      }
      return config_error("target.scale: group \"" + name + "\" needs canonical names: " +
                              (rig ? "rig \"" + rig->name + "\" does not map its joints"
                                   : std::string("give a source rig")) +
                              " (skeleton \"" + reference.name() + "\")",
                          name);
    }
    if (as_joint) {
      joint_entries.emplace_back(*as_joint, factor);
      continue;
    }
    if (const auto j = key_joint(name)) {
      joint_entries.emplace_back(*j, factor);
      continue;
    }
    std::vector<std::string> candidates(groups.begin(), groups.end());
    for (const std::string& jn : reference.names()) candidates.push_back(jn);
    if (rig)
      for (const auto& [key, j] : keys) candidates.push_back(key);
    return config_error("target.scale: \"" + name + "\" is neither a group nor a joint of skeleton \"" +
                            reference.name() + "\"" + closest_suffix(name, candidates),
                        name);
  }
  for (const auto& [j, factor] : joint_entries) fac.set_bones_of(reference, j, factor, kJoint);

  SkeletonDesc desc = reference.to_desc();
  desc.name = reference.name() + "_scaled";
  for (int j = 1; j < n; ++j) desc.joints[static_cast<size_t>(j)].offset *= fac.offset[static_cast<size_t>(j)];
  for (int j = 0; j < n; ++j) {
    auto& es = desc.joints[static_cast<size_t>(j)].end_site;
    if (es) *es *= fac.end_site[static_cast<size_t>(j)];
  }
  MOTIONMILL_ASSIGN_OR_RETURN(Skeleton scaled, build_skeleton(desc));
  // Keep the rest pose on the same floor: the lowest rest point keeps its height.
  const int up = axis_index(reference.up_axis());
  const auto lowest = [up](const Skeleton& s) {
    double lo = INFINITY;
    for (const Vec3& p : rest_points_with_end_sites(s)) lo = std::min(lo, p[up]);
    return lo;
  };
  const double shift = lowest(reference) - lowest(scaled);
  if (shift != 0.0) {
    desc.joints[0].offset[up] += shift;
    MOTIONMILL_ASSIGN_OR_RETURN(scaled, build_skeleton(desc));
  }
  return scaled;
}

}  // namespace motionmill
