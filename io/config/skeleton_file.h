#pragma once
// Skeleton files (DESIGN §10 "Skeleton file"): a target neutral model (or the topology of
// joint-position input) without a BVH.
//
//   name = "robot"              # optional; default: the file stem
//   up_axis = "y"               # "y" | "z" (optional; default "y")
//   [[joint]]                   # parents before children
//   name = "Hips"
//   parent = ""                 # "" or absent = the root
//   offset = [0.0, 90.0, 0.0]   # rest position in the parent's frame (required)
//   end_site = [0.0, 10.0, 0.0] # optional: tip of a leaf bone, in this joint's frame
//
// Rejected (ErrorCode::kConfig with the file, line and column): TOML syntax errors,
// unknown keys (top level and per joint, with a suggestion), wrong types, non-finite
// numbers, an up_axis other than "y"/"z", no [[joint]], a joint without name or offset,
// an empty or duplicate name (naming the first line). load_skeleton() adds
// build_skeleton()'s checks (unknown parent, parent after child, a second root), reported
// at the offending joint's line.

#include <string>
#include <string_view>
#include <vector>

#include "engine/core/result.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill::io {

Result<SkeletonDesc> load_skeleton_file(const std::string& path);
Result<SkeletonDesc> parse_skeleton_file(std::string_view text, const std::string& path_for_messages);

// load_skeleton_file + build_skeleton.
Result<Skeleton> load_skeleton(const std::string& path);
Result<Skeleton> parse_skeleton(std::string_view text, const std::string& path_for_messages);

// A topology for joint-position input: its joints may be listed in the dataset's column
// order, parents before children or not (Kinect v2 / NTU RGB+D lists Neck before its parent
// SpineShoulder). `skeleton` has them parents first (engine/skeleton/parent_first_order.h);
// file_order[k] is the place in the file of its joint k (empty: the same order). Errors
// as load_skeleton's, at the joint's line. A target body keeps load_skeleton: its file's
// order is its archive's joint order.
struct PositionsTopology {
  SkeletonDesc skeleton;
  std::vector<size_t> file_order;
};
Result<PositionsTopology> load_positions_topology(const std::string& path);
Result<PositionsTopology> parse_positions_topology(std::string_view text, const std::string& path_for_messages);

// The inverse: writes `skeleton` as a skeleton file (atomically, via PATH.partial), with
// enough digits that reading it back gives the same offsets bit for bit. Rejects an
// x-up skeleton (the format has "y" and "z" only).
Status write_skeleton_file(const std::string& path, const Skeleton& skeleton);
// The text write_skeleton_file writes.
Result<std::string> skeleton_file_text(const Skeleton& skeleton);

}  // namespace motionmill::io
