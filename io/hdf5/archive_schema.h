#pragma once
// Schema v1 of the motionmill HDF5 archive (DESIGN §7): names and the pieces that both the
// writer (resume, skeleton checks) and the reader need. Internal to io/hdf5.

#include <string>

#include "engine/skeleton/skeleton.h"
#include "io/hdf5/h5_io.h"

namespace motionmill::io::schema {

inline constexpr const char* kSchemaName = "motionmill.archive";
inline constexpr int kSchemaVersion = 1;
inline constexpr const char* kQuaternionLayout = "wxyz";
inline constexpr const char* kStatusComplete = "complete";

// "x" | "y" | "z".
const char* axis_name(Axis axis);
Result<Axis> parse_axis(const std::string& text, const h5::Where& where, const std::string& attr_name);

// Checks the root attributes schema == "motionmill.archive" and schema_version: 1 is read,
// a newer version is kUnsupported, anything else kBadStructure.
Status check_schema(hid_t file, const std::string& path);

// Reads /skeletons/<name>: names, parents, offsets, end_sites (NaN rows = none; optional),
// attr up_axis (optional, default y); shapes are checked against the number of names and
// the tree is validated by build_skeleton (errors name the dataset).
Result<Skeleton> read_skeleton_group(hid_t file, const std::string& path, const std::string& name);

// Same joints, parents, up axis, and offsets / end sites equal after rounding to float32
// (what the archive stores).
bool same_stored_skeleton(const Skeleton& a, const Skeleton& b);

}  // namespace motionmill::io::schema
