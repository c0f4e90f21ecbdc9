#include "io/positions/topology_columns.h"

#include <algorithm>
#include <cstddef>
#include <unordered_map>

namespace motionmill::io {

Result<std::vector<size_t>> topology_columns(const SkeletonDesc& topology, std::span<const size_t> file_order,
                                             std::span<const std::string> header_names, const std::string& path,
                                             std::vector<std::string>& warnings) {
  const size_t n = topology.joints.size();
  std::vector<size_t> columns(n);
  for (size_t k = 0; k < n; ++k) columns[k] = file_order.empty() ? k : file_order[k];
  if (header_names.empty()) return columns;

  std::unordered_map<std::string, size_t> column_of;
  for (size_t c = 0; c < header_names.size(); ++c) column_of.emplace(header_names[c], c);
  size_t named = 0;
  const std::string* missing = nullptr;
  for (const JointDesc& j : topology.joints) {
    if (column_of.contains(j.name)) ++named;
    else if (missing == nullptr) missing = &j.name;
  }
  if (named == 0) {
    warnings.push_back(path + ": warning: the header names none of the topology's joints (first column \"" +
                       header_names[0] + "\"); columns are taken in the topology file's order");
    return columns;
  }
  if (missing != nullptr) {
    ErrorContext ctx;
    ctx.file = path;
    ctx.joint = *missing;
    return Status(ErrorCode::kBadStructure,
                  "the header names " + std::to_string(named) + " of the topology's " + std::to_string(n) +
                      " joints but not this one (columns are matched by name when the header names them)",
                  std::move(ctx));
  }
  for (size_t k = 0; k < n; ++k) columns[k] = column_of.at(topology.joints[k].name);
  return columns;
}

void select_columns(std::vector<Vec3>& positions, std::span<const size_t> columns) {
  const size_t n = columns.size();
  bool identity = true;
  for (size_t k = 0; k < n; ++k) identity = identity && columns[k] == k;
  if (identity || n == 0) return;
  std::vector<Vec3> frame(n);
  for (size_t base = 0; base + n <= positions.size(); base += n) {
    for (size_t k = 0; k < n; ++k) frame[k] = positions[base + columns[k]];
    std::copy(frame.begin(), frame.end(), positions.begin() + static_cast<std::ptrdiff_t>(base));
  }
}

}  // namespace motionmill::io
