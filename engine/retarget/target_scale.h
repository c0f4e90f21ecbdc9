#pragma once
// [target.scale] (DESIGN §10): the seed's target, the reference skeleton with other bone
// lengths.
//
// A bone is the rest offset of a joint's child (or its end site); it belongs to the joint
// that rotates it (its parent). Factors:
//   - a joint name scales the bone(s) that joint rotates: the offsets of its children
//     and its end site. A canonical key of the rig (e.g. "LeftForeArm" through the rig's
//     map) addresses the joint it maps to;
//   - a group, by canonical names (through the rig, or the joint names themselves when
//     there is no rig):
//       arms  = bones of Left/RightUpperArm, Left/RightLowerArm (not clavicle, not hand)
//       legs  = bones of Left/RightUpperLeg, Left/RightLowerLeg
//       spine = the offsets of the chain joints after Hips up to and including Neck
//       neck  = bones of Neck (+ UpperNeck)
//       head  = bones of Head
//       hands = bones of Left/RightHand and of every joint below them (fingers)
//       feet  = bones of Left/RightFoot and of every joint below them (Toes)
//   - a joint name wins over its group; `default_factor` applies to every other bone.
// The root offset is not a bone: its up component is shifted so that the lowest rest
// point (joints and end sites) stays at the same height (the rest pose keeps standing on
// the same floor). The result is named "<reference name>_scaled".
//
// Rejected (kConfig): a factor that is not positive and finite; a name that is neither a
// group, a joint nor a rig key (with the closest names); a group whose canonical joints
// cannot be found: "group \"arms\" needs canonical names: give a source rig".

#include <string>
#include <utility>
#include <vector>

#include "engine/core/result.h"
#include "engine/rig/rig.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct ScaleSpec {
  double default_factor = 1.0;
  // Group or joint name -> factor, in the config's order.
  std::vector<std::pair<std::string, double>> entries;
};

// The group names understood by ScaleSpec entries.
std::span<const std::string> scale_group_names();

Result<Skeleton> scale_skeleton(const Skeleton& reference, const Rig* rig, const ScaleSpec& spec);

}  // namespace motionmill
