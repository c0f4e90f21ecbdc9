#pragma once
// The rig presets shipped in configs/rigs/, embedded in the binary at configure time
// (io/CMakeLists.txt), so rig inference works wherever motionmill is installed.

#include <span>
#include <string_view>
#include <vector>

#include "engine/core/result.h"
#include "engine/rig/rig.h"

namespace motionmill::io {

struct EmbeddedRigFile {
  std::string_view file_name;  // "cmu.toml"
  std::string_view text;
};

// The preset files, by file name.
std::span<const EmbeddedRigFile> builtin_rig_files();

// Every preset parsed (parsed once; an embedded file that does not parse is a build bug,
// reported as an error naming it).
Result<std::vector<Rig>> builtin_rigs();

}  // namespace motionmill::io
