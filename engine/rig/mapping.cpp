#include "engine/rig/mapping.h"

#include <algorithm>
#include <cctype>
#include <unordered_map>

#include "engine/skeleton/measure.h"

namespace motionmill {

int JointMapping::num_mapped() const {
  return static_cast<int>(std::count_if(reference_of_target.begin(), reference_of_target.end(),
                                        [](JointIndex r) { return r != kNoParent; }));
}

JointIndex JointMapping::mapped_ancestor(const Skeleton& target, JointIndex target_joint) const {
  for (JointIndex a = target.parent(target_joint); a != kNoParent; a = target.parent(a)) {
    if (is_mapped(a)) return a;
  }
  return kNoParent;
}

namespace {

// A mapped target root with mapped joints below it is left out when, over each body's
// leg, its rest distance to each of them differs from the reference pair's by more than a
// quarter of a leg: sst20's moving "root" sits on its hips (the pelvis at offset 0) and
// Unreal's static "root" on the floor, a pelvis height below its pelvis, so pairing the
// two through the "Root" key both presets have put the static root on the hips and the
// whole body a pelvis height up in the air (and the other way, the hips on the floor).
// Unmapped, the target's topmost mapped joint carries the body's place (plan.h).
void leave_out_a_root_at_another_place(const Skeleton& reference, const Skeleton& target, JointMapping& m) {
  if (target.num_joints() == 0 || !m.is_mapped(0)) return;
  const double target_leg = leg_chain_length(target), reference_leg = leg_chain_length(reference);
  if (!(target_leg > 0.0) || !(reference_leg > 0.0)) return;
  const std::vector<Vec3> t_rest = target.rest_positions(), r_rest = reference.rest_positions();
  const auto r0 = static_cast<size_t>(m.reference_of_target[0]);
  int below = 0;
  for (JointIndex d = 1; d < target.num_joints(); ++d) {
    if (!m.is_mapped(d) || m.mapped_ancestor(target, d) != 0) continue;
    const auto rd = static_cast<size_t>(m.reference_of_target[static_cast<size_t>(d)]);
    const double t = (t_rest[static_cast<size_t>(d)] - t_rest[0]).norm() / target_leg;
    const double r = (r_rest[rd] - r_rest[r0]).norm() / reference_leg;
    if (std::abs(t - r) <= 0.25) return;  // one joint below sits where the reference's does
    ++below;
  }
  if (below == 0) return;
  m.reference_of_target[0] = kNoParent;
  m.canonical_of_target[0].clear();
}

}  // namespace

int edit_distance(std::string_view a, std::string_view b) {
  // Case-insensitive Damerau-Levenshtein (optimal string alignment): an adjacent swap
  // ("dampnig") is one edit, as users type it.
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const size_t n = a.size(), m = b.size();
  std::vector<int> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (size_t j = 0; j <= m; ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= m; ++j) {
      const int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

std::vector<std::string> closest_names(std::string_view name, std::span<const std::string> candidates, int max) {
  // Beyond about two thirds of the name's length a suggestion is noise rather than a typo
  // (LeftArmm -> LeftForeArm is 5 edits and still useful).
  const int limit = std::max(3, static_cast<int>(2 * name.size()) / 3);
  std::vector<std::pair<int, size_t>> scored;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const int d = edit_distance(name, candidates[i]);
    if (d <= limit) scored.emplace_back(d, i);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& [d, i] : scored) {
    if (static_cast<int>(out.size()) >= max) break;
    if (std::find(out.begin(), out.end(), candidates[i]) == out.end()) out.push_back(candidates[i]);
  }
  return out;
}

std::string closest_suffix(std::string_view name, std::span<const std::string> candidates) {
  const std::vector<std::string> near = closest_names(name, candidates);
  if (near.empty()) return {};
  std::string s = " (closest: ";
  for (size_t i = 0; i < near.size(); ++i) s += (i ? ", " : "") + near[i];
  return s + ")";
}

namespace {
// A joint name without its namespace prefix ("mixamorig1:Hips" -> "Hips").
std::string_view unqualified(std::string_view name) {
  const size_t colon = name.rfind(':');
  return colon == std::string_view::npos ? name : name.substr(colon + 1);
}

}  // namespace

// Exporters number the namespace prefix per character: mixamorig:, mixamorig1:, ...
std::vector<JointIndex> rig_entry_joints(const Skeleton& skeleton, const std::string& name) {
  if (const std::optional<JointIndex> j = skeleton.find(name)) return {*j};
  std::vector<JointIndex> out;
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j)
    if (unqualified(skeleton.joint_name(j)) == unqualified(name)) out.push_back(j);
  return out;
}

Result<std::vector<std::pair<std::string, JointIndex>>> canonical_joints(const Skeleton& skeleton,
                                                                          const Rig* rig) {
  std::vector<std::pair<std::string, JointIndex>> out;
  if (rig == nullptr) {
    out.reserve(static_cast<size_t>(skeleton.num_joints()));
    for (JointIndex j = 0; j < skeleton.num_joints(); ++j) out.emplace_back(skeleton.joint_name(j), j);
    return out;
  }
  std::unordered_map<std::string, size_t> seen;
  for (const auto& [key, joint_name] : rig->map) {
    ErrorContext ctx;
    ctx.joint = joint_name;
    ctx.dataset = "map." + key;
    if (!seen.emplace(key, out.size()).second)
      return Status(ErrorCode::kConfig, "rig \"" + rig->name + "\": key " + key + " is listed twice", ctx);
    const std::vector<JointIndex> found = rig_entry_joints(skeleton, joint_name);
    if (found.empty())
      return Status(ErrorCode::kNotFound,
                    "rig \"" + rig->name + "\": " + key + " = \"" + joint_name + "\": no such joint in skeleton \"" +
                        skeleton.name() + "\"" + closest_suffix(joint_name, skeleton.names()),
                    ctx);
    if (found.size() > 1) {
      std::string names;
      for (const JointIndex j : found) names += (names.empty() ? "" : ", ") + skeleton.joint_name(j);
      return Status(ErrorCode::kNotFound,
                    "rig \"" + rig->name + "\": " + key + " = \"" + joint_name + "\": skeleton \"" + skeleton.name() +
                        "\" has no such joint, and " + std::to_string(found.size()) +
                        " match it up to their namespace prefix (" + names + "): name one exactly",
                    ctx);
    }
    out.emplace_back(key, found[0]);
  }
  return out;
}

Result<JointMapping> map_joints(const Skeleton& reference, const Rig* reference_rig, const Skeleton& target,
                                const Rig* target_rig) {
  MOTIONMILL_ASSIGN_OR_RETURN(const auto reference_keys, canonical_joints(reference, reference_rig));
  MOTIONMILL_ASSIGN_OR_RETURN(const auto target_keys, canonical_joints(target, target_rig));
  std::unordered_map<std::string, JointIndex> reference_of_key;
  for (const auto& [key, j] : reference_keys) reference_of_key.emplace(key, j);

  JointMapping m;
  m.reference_of_target.assign(static_cast<size_t>(target.num_joints()), kNoParent);
  m.canonical_of_target.assign(static_cast<size_t>(target.num_joints()), std::string());
  for (const auto& [key, t] : target_keys) {
    const auto it = reference_of_key.find(key);
    if (it == reference_of_key.end() || m.is_mapped(t)) continue;
    m.reference_of_target[static_cast<size_t>(t)] = it->second;
    m.canonical_of_target[static_cast<size_t>(t)] = key;
  }
  leave_out_a_root_at_another_place(reference, target, m);
  const auto describe = [](const Skeleton& s, const Rig* rig) {
    return "\"" + s.name() + "\"" + (rig ? " (rig \"" + rig->name + "\")" : std::string(" (joint names)"));
  };
  if (m.num_mapped() == 0)
    return Status(ErrorCode::kBadStructure, "mapping maps nothing: reference " + describe(reference, reference_rig) +
                                                " and target " + describe(target, target_rig) +
                                                " share no joint key (give a rig for each side)");

  for (JointIndex k = 0; k < target.num_joints(); ++k) {
    if (!m.is_mapped(k)) continue;
    const JointIndex a = m.mapped_ancestor(target, k);
    if (a == kNoParent) continue;
    const JointIndex rk = m.reference_of_target[static_cast<size_t>(k)];
    const JointIndex ra = m.reference_of_target[static_cast<size_t>(a)];
    if (rk != ra && reference.is_ancestor_or_self(ra, rk)) continue;
    ErrorContext ctx;
    ctx.joint = target.joint_name(k);
    return Status(ErrorCode::kBadStructure,
                  "crossed mapping: target joint \"" + target.joint_name(k) + "\" (" +
                      m.canonical_of_target[static_cast<size_t>(k)] + ") follows reference joint \"" +
                      reference.joint_name(rk) + "\", which is not below reference joint \"" +
                      reference.joint_name(ra) + "\" followed by its mapped ancestor \"" + target.joint_name(a) +
                      "\" (" + m.canonical_of_target[static_cast<size_t>(a)] + ")",
                  ctx);
  }
  return m;
}

}  // namespace motionmill
