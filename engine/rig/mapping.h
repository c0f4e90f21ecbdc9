#pragma once
// Joint mapping between two skeletons through rigs (DESIGN §3, §10).
//
// Keys: a skeleton with a rig is addressed through the rig's canonical keys (the rig's
// [map]: key -> this skeleton's joint name); a skeleton without a rig uses its own joint
// names as keys. Two skeletons are paired through the keys both sides have: both rigs ->
// shared canonical keys; one rig -> the rig side's keys against the other side's names;
// no rigs -> identical names.
//
// A rig entry names a joint exactly, or up to a namespace prefix ("mixamorig:Hips" finds
// "mixamorig1:Hips" or "Hips") when exactly one joint matches that way.
//
// Rejected (kNotFound / kBadStructure / kConfig, the message names rig, key, joint):
//   - a rig entry naming a joint the skeleton does not have (with up to 3 closest names),
//   - a rig listing one key twice,
//   - a mapping that maps nothing,
//   - a crossed mapping: a mapped target joint whose reference joint is not a strict
//     descendant of the reference joint mapped to the target joint's nearest mapped
//     ancestor (the two trees would be paired inconsistently).
// A target joint reached by two keys keeps the first (rig order).
// A mapped target root whose rest distance to every mapped joint below it differs from the
// reference pair's by over a quarter of a leg (each body's leg_chain_length) is left
// unmapped: one root on the hips, the other on the floor (sst20's and Unreal's "root").

#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/core/result.h"
#include "engine/rig/rig.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

// For each target joint, the reference joint it follows (kNoParent = unmapped).
struct JointMapping {
  std::vector<JointIndex> reference_of_target;   // [J_target]
  std::vector<std::string> canonical_of_target;  // [J_target]: key used, "" if unmapped

  int num_mapped() const;
  bool is_mapped(JointIndex target_joint) const {
    return reference_of_target[static_cast<size_t>(target_joint)] != kNoParent;
  }
  // The nearest mapped proper ancestor of a target joint, or kNoParent.
  JointIndex mapped_ancestor(const Skeleton& target, JointIndex target_joint) const;
};

Result<JointMapping> map_joints(const Skeleton& reference, const Rig* reference_rig, const Skeleton& target,
                                const Rig* target_rig);

// Canonical key -> joint index on one skeleton: the rig's entries in rig order, or (no rig)
// every joint by its own name, in joint order. Rejects rig entries naming missing joints
// and duplicate keys.
Result<std::vector<std::pair<std::string, JointIndex>>> canonical_joints(const Skeleton& skeleton,
                                                                          const Rig* rig);

// Up to `max` candidates closest to `name` by edit distance (case-insensitive), nearest
// first (ties keep candidate order); candidates further than about two thirds of the name's length
// are not suggested.
std::vector<std::string> closest_names(std::string_view name, std::span<const std::string> candidates,
                                       int max = 3);

// The joints a rig entry names: its exact joint, else every joint whose name matches it once
// both lose their namespace prefix ("mixamorig:Hips" finds "mixamorig1:Hips" or "Hips").
// One element: the entry names that joint; none or several: it names none.
std::vector<JointIndex> rig_entry_joints(const Skeleton& skeleton, const std::string& joint_name);

// Levenshtein distance, case-insensitive.
int edit_distance(std::string_view a, std::string_view b);

// " (closest: A, B)" or "" when there is nothing close: for error messages.
std::string closest_suffix(std::string_view name, std::span<const std::string> candidates);

}  // namespace motionmill
