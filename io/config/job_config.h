#pragma once
// Job config (DESIGN §10 "Job config"): a TOML file -> JobSpec, plain structs whose string
// fields are already checked against their allowed values. configs/default.toml is the
// commented reference of every key (default_job_toml() returns the same text).
//
// Paths (source.files, source.skeleton/rig, target.bvh/skeleton/rig, output.archive,
// output.bvh_dir) are relative to the config file's folder and come out absolute and
// lexically normal; "" stays "" (= not given).
//
// Rejected, each as ErrorCode::kConfig with context.file = the config path and
// context.line/column of the offending key or value, message forms:
//   run.toml:14:18: error: solver.max_iterations: expected integer, got string "ten"
//   run.toml:20:1: error: unknown key "solver.lamda" (did you mean "solver.lambda"?)
//   run.toml:9:18: error: retarget.rest_alignment: expected "bone_direction" or "none", got "bone"
//  - TOML syntax errors; unknown keys or tables anywhere (except in [target.scale], whose
//    keys are group or joint names);
//  - values of the wrong type; non-finite floats; strings outside their allowed values;
//  - ranges: output.compression 0..9, solver.lambda > 0, solver.max_iterations >= 1,
//    solver.tolerance > 0, solver.blend_frames >= 0, job.threads >= 0, contact thresholds
//    >= 0, constraint weight > 0, scale factors > 0, frames = [a, b] with 0 <= a <= b;
//  - [target]: not exactly one of bvh / skeleton / [target.scale];
//  - [[constraint]]: missing type or joints, a joint count other than touch 2 and
//    pin/plant/floor 1, `target`/`distance` on a non-touch constraint, `point` on a
//    non-pin constraint, a pin without `point`;
//  - with expand_files: a pattern or file that matches no .bvh/.npy/.csv file (naming the
//    pattern and its line), an explicit file with another extension, .npy/.csv input
//    without source.skeleton;
//  - with require_files: an empty source.files, and a referenced skeleton/rig/target file
//    that does not exist.
// Thread-safety: pure functions (load_job reads the filesystem).

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/core/result.h"

namespace motionmill::io {

struct SourceSpec {
  std::vector<std::string> patterns;  // as written in the config
  std::vector<std::string> files;     // expanded, absolute, sorted, de-duplicated
  std::vector<int> pattern_lines;     // line of each pattern (for messages downstream)
  std::string skeleton, rig;          // resolved paths or ""
  std::string neutral = "rest";       // rest | first_frame
  // auto (guessed from each clip's poses) | x | y | z | -x | -y | -z (an up pointing down
  // that axis: the clip is turned a half turn so that it stands)
  std::string up_axis = "auto";
  double fps = 30.0;  // frame rate of positions files (they carry none); BVH files carry their own
};

struct TargetSpec {
  std::string bvh, skeleton, rig;  // resolved paths or ""
  std::string neutral = "rest";    // rest | first_frame
  bool has_scale = false;          // a [target.scale] table is present
  double scale_default = 1.0;
  // Group (arms, legs, spine, neck, head, hands, feet) or joint name -> factor, in file order.
  std::vector<std::pair<std::string, double>> scale;
};

struct RetargetSpec {
  std::string rest_alignment = "bone_direction";  // | none
  std::string root_translation = "leg_ratio";     // | copy | scale
  std::array<double, 3> root_scale{1, 1, 1};       // when root_translation = [sx, sy, sz] ("scale")
};

struct ContactsSpec {
  bool enabled = false;  // a [contacts] table is present
  bool feet = true;
  double foot_height = 0, foot_speed = 0;  // 0 = derived from the skeleton's size
  std::vector<std::array<std::string, 2>> pairs;
  double pair_distance = 0;
};

struct ConstraintSpec {
  std::string clip = "*", type;  // clip name (file stem) or "*"; touch | pin | plant | floor
  std::vector<std::string> joints;  // target names or canonical keys; touch 2, others 1
  long long first = 0, last = 0;  // inclusive; frames = [a, b]
  bool has_frames = false;        // false: the whole clip
  std::string target = "midpoint";  // touch: midpoint | reference
  bool distance_from_reference = true;  // touch: distance = "reference"
  double distance = 0;                  // touch: distance = <number> (>= 0)
  std::array<double, 3> point{0, 0, 0};  // pin
  double weight = 1000.0;
  int line = 0;  // line of the [[constraint]] header, for messages
};

struct SolverSpec {
  std::string method = "lm";  // | gradient_descent
  std::string mode = "soft";  // | hard
  double lambda = 1000.0;
  int max_iterations = 100;
  double tolerance = 1e-6;
  int blend_frames = 5;
};

struct OutputSpec {
  std::string archive;  // resolved; default "out/result.h5" next to the config
  bool positions = true;
  int compression = 4;  // gzip level 0..9, 0 = none
  std::string bvh_dir;  // resolved, or "" = no BVH output
};

struct JobSpec {
  std::string path, directory, text;  // the config file, its folder (absolute), its whole text
  SourceSpec source;
  TargetSpec target;
  RetargetSpec retarget;
  ContactsSpec contacts;
  std::vector<ConstraintSpec> constraints;
  SolverSpec solver;
  OutputSpec output;
  int threads = 0;  // [job] threads, 0 = all cores
};

struct JobLoadOptions {
  bool expand_files = true;   // false: keep source patterns only (retarget --config)
  bool require_files = true;  // source.files non-empty, referenced files exist
  bool require_target = true;  // false: [target] may be absent (given on the command line)
};

// Reads and parses the config file.
Result<JobSpec> load_job(const std::string& path, const JobLoadOptions& options = {});
// Parses config text; relative paths resolve against the folder of `path_for_messages`.
Result<JobSpec> parse_job(std::string_view text, const std::string& path_for_messages,
                          const JobLoadOptions& options = {});

// Stable hex hash (16 digits) of every setting that changes results: source skeleton/rig
// (path relative to the job folder + file contents), neutral, target, retarget, contacts,
// constraints, solver, output.positions. Not the source file list, archive path,
// compression, bvh_dir or thread count. Reads the referenced files.
std::string config_hash(const JobSpec& job);

// The text of configs/default.toml: the default job, every key commented.
std::string default_job_toml();

}  // namespace motionmill::io
