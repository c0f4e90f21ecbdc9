#pragma once
// Rig preset files (DESIGN §10 "Rig preset", configs/rigs/NAME.toml): a rig's joint
// names -> canonical humanoid names.
//
//   name = "cmu"            # optional; default: the file stem
//   up_axis = "y"           # "y" | "z" (optional; default "y")
//   length_unit = "cm"      # optional, informative
//   [map]                   # canonical key = this rig's joint name
//   Hips = "Hips"
//   Spine = "LowerBack"
//
// Rig::map keeps the [map] entries in file order. Rejected (ErrorCode::kConfig, with the
// file, line and column): TOML syntax errors, unknown top-level keys (with a suggestion),
// wrong value types, an up_axis other than "y"/"z", a missing or empty [map], an empty
// joint name, and one joint mapped under two canonical keys (naming both lines).
// Whether the mapped joints exist in a skeleton is checked where the rig meets one.

#include <string>
#include <string_view>

#include "engine/core/result.h"
#include "engine/rig/rig.h"

namespace motionmill::io {

Result<Rig> load_rig(const std::string& path);
// `path_for_messages` also gives the default name (its stem).
Result<Rig> parse_rig(std::string_view text, const std::string& path_for_messages);

}  // namespace motionmill::io
