#pragma once
// The benchmarks' clip fixture is the tests' (tests/common/retargeted_clip.h).

#include "tests/common/retargeted_clip.h"

namespace motionmill::bench {

using fixture::RetargetedClip;

inline std::string source_path(const std::string& relative) { return fixture::fixture_path(relative); }

}  // namespace motionmill::bench
