#pragma once
// SkeletonDesc: an editable, named joint tree as a reader or a user produces it. Nothing
// is validated here; build_skeleton() is the one place that rejects bad structure.

#include <optional>
#include <string>
#include <vector>

#include "engine/core/types.h"

namespace motionmill {

struct JointDesc {
  std::string name;
  std::string parent;  // empty = root
  Vec3 offset = Vec3::Zero();  // rest position in the parent's frame (the root's: in world)
  // BVH "End Site" below this joint (kept so that writers can write it back, and used as
  // the tip of leaf bones for measurements).
  std::optional<Vec3> end_site;
};

struct SkeletonDesc {
  std::string name;
  Axis up_axis = Axis::kY;
  std::vector<JointDesc> joints;  // parents before children (a BVH's order)
};

}  // namespace motionmill
