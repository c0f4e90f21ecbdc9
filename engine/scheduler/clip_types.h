#pragma once
// The units of work the library scheduler moves between its stages. The engine knows no
// file format: sources (io/) turn files into LoadedClip, sinks (io/) write ProcessedClip.

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/status.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

// One entry of the clip list, in the job's deterministic (sorted) order.
struct ClipTask {
  size_t index = 0;    // position in the full clip list
  std::string name;    // archive key (file stem, made unique by the source)
  std::string source;  // path as the user gave it
};

struct LoadedClip {
  ClipTask task;
  std::string source_sha256;
  std::string length_unit;
  Skeleton skeleton;  // the reference skeleton (from the file, or recovered from positions)
  Motion motion;      // the reference motion
  bool rest_is_a_frame = false;  // the skeleton's rest pose is a frame of the motion (positions input)
  std::vector<std::string> warnings;
  double seconds_read = 0;
};

// A constraint as enforced, for the archive's constraints/ group.
struct ConstraintSummary {
  std::string type;
  std::vector<std::string> joints;
  long long first = 0, last = 0;
  double weight = 0;
  bool detected = false;
  std::vector<std::pair<std::string, double>> attrs;
  std::vector<std::pair<std::string, std::vector<float>>> series;
};

struct StageSeconds {
  double read = 0, reference_fk = 0, detect = 0, transfer = 0, target_fk = 0, solve = 0, metrics = 0,
         write = 0;
};

struct ProcessedClip {
  ClipTask task;
  std::string source_sha256;
  std::string length_unit;
  std::string skeleton_name;  // the target skeleton's archive key
  const Skeleton* target = nullptr;  // owned by the processor; outlives the run
  Motion motion;                     // target motion
  LargeVector<Vec3> positions;       // [F*J] target joint positions, or empty
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::pair<std::string, std::vector<float>>> metric_series;
  std::vector<ConstraintSummary> constraints;
  std::vector<std::string> warnings;
  StageSeconds seconds;
};

// What the writer stage receives for every clip, in clip-list order.
struct ClipOutcome {
  ClipTask task;
  Status error;                  // ok when `clip` holds the result
  ProcessedClip clip;
  std::vector<std::string> warnings;
};

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace motionmill
