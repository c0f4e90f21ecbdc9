#pragma once
// A human-readable summary of an archive for `motionmill inspect FILE.h5`: root attributes
// (job_config shown by its size, not its text), skeletons with joint counts, each clip with
// its status, frames, fps, skeleton, the shape of every dataset and the metrics
// attributes, then the failures with their messages. Incomplete clips (no status: the
// writer was interrupted) are listed as such, not treated as errors.

#include <string>

#include "engine/core/result.h"

namespace motionmill::io {

Result<std::string> summarize_archive(const std::string& path);

}  // namespace motionmill::io
