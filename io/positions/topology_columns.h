#pragma once
// Which column of a positions file holds each joint of the topology.
//
// The topology is in parent-first order (engine/skeleton/parent_first_order.h); without
// names, column k of the file is the topology file's k-th joint (`file_order` maps the
// parent-first joints back to it). A CSV header names its columns ("Hips_x,..."): when
// every topology joint has a named column they are matched by name, in any order; a
// header that names none of them is ignored with a warning (columns in file order), and
// one that names some but not all is an error naming the first joint without a column.

#include <span>
#include <string>
#include <vector>

#include "engine/core/result.h"
#include "engine/core/types.h"
#include "engine/skeleton/skeleton_desc.h"

namespace motionmill::io {

// columns[k] = the file column of topology joint k. `path` names the file in messages.
Result<std::vector<size_t>> topology_columns(const SkeletonDesc& topology, std::span<const size_t> file_order,
                                             std::span<const std::string> header_names, const std::string& path,
                                             std::vector<std::string>& warnings);

// Frame-major positions [F x J] with each frame's joints picked by `columns`.
void select_columns(std::vector<Vec3>& positions, std::span<const size_t> columns);

}  // namespace motionmill::io
