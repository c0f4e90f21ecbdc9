#pragma once
// A joint list in any order -> the order build_skeleton needs (root first, every parent
// before its children). Joint-position datasets fix their column order by the capture
// device, not the tree: Kinect v2 (NTU RGB+D) lists Neck as joint 2 under SpineShoulder,
// joint 20. The result keeps the given order wherever it already works (an ordered list
// comes back as 0, 1, 2, ...): each step takes the lowest-listed joint whose parent is
// placed.
//
// Rejected (ErrorCode::kBadStructure naming the joint): no root or a second one, a parent
// that is not in the list, a joint on a parent cycle (never reachable from the root).
// Duplicate and empty names are left to build_skeleton.

#include <vector>

#include "engine/core/result.h"
#include "engine/skeleton/skeleton_desc.h"

namespace motionmill {

// order[k] = index in desc.joints of the joint placed k-th.
Result<std::vector<size_t>> parent_first_order(const SkeletonDesc& desc);

// desc with its joints in `order` (a permutation from parent_first_order).
SkeletonDesc reordered(const SkeletonDesc& desc, const std::vector<size_t>& order);

}  // namespace motionmill
