#pragma once
// The records an HDF5 archive (schema v1, DESIGN §7) holds, as plain structs: what the
// writer takes and the reader gives back. Units are the clip's own (length_unit); frames
// are 0-based; every per-frame array is frame-major.

#include <string>
#include <utility>
#include <vector>

#include "engine/core/types.h"
#include "engine/motion/motion.h"

namespace motionmill::io {

// One enforced constraint: /clips/<clip>/constraints/<index>_<type>.
struct ConstraintRecord {
  std::string type;                 // "touch" | "pin" | "plant" | "floor" | ...; an HDF5 name part
  std::vector<std::string> joints;  // stored as one string, joined by ',' (names must not hold ',')
  long long first = 0, last = 0;    // inclusive frame span (attr frames = [first, last])
  double weight = 0;
  std::vector<std::pair<std::string, double>> attrs;               // extra float64 attrs
  std::vector<std::pair<std::string, std::vector<float>>> series;  // float32[F'] datasets (e.g. residual)
};

// One clip: /clips/<name>.
struct ClipRecord {
  std::string name, source, source_sha256, skeleton, length_unit, up_axis = "y", config_hash;
  // Written last; only "complete" clips are carried over by a resumed job.
  std::string status = "complete";
  Motion motion;                // fps, local rotations [F*J], root translations [F], joint translations
  LargeVector<Vec3> positions;  // world joint positions [F*J] (frame-major) or empty
  std::vector<std::pair<std::string, double>> metrics;                    // attrs of metrics/
  std::vector<std::pair<std::string, std::vector<float>>> metric_series;  // float32[F] datasets of metrics/
  std::vector<ConstraintRecord> constraints;
};

// A clip that could not be processed: /failures/<clip>.
struct FailureRecord {
  std::string clip, source, error;  // error: the message a user sees
};

}  // namespace motionmill::io
