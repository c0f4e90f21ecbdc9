#pragma once
// Rig: a name map from a rig's own joint names to canonical humanoid names (DESIGN §10).
// Canonical names are Unity's humanoid bone names (Hips, Spine, Chest, UpperChest, Neck,
// Head, LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand, LeftUpperLeg, LeftLowerLeg,
// LeftFoot, LeftToes, Right* twins, fingers LeftThumbProximal ... RightLittleDistal), plus
// any key of a rig's own (UpperNeck, LeftHipJoint, ...). Two rigs pair through the keys
// they share.

#include <string>
#include <utility>
#include <vector>

#include "engine/core/types.h"

namespace motionmill {

struct Rig {
  std::string name;
  Axis up_axis = Axis::kY;
  std::string length_unit;  // informative ("cm", "m", "inch", ...)
  // (canonical key, this rig's joint name), in the order the rig file lists them.
  std::vector<std::pair<std::string, std::string>> map;
};

}  // namespace motionmill
