#pragma once
// FileClipSource: the scheduler's ClipSource over a list of motion files.
//   .bvh            -> skeleton + motion as read (io/bvh)
//   .npy / .csv     -> joint positions + a topology (skeleton file), rotations recovered
//                      in closed form (engine/recover, DESIGN Algorithm 1)
// Clip names are file stems; two files with one stem are an error at creation (the
// archive keys clips by name). load() is thread-safe.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/scheduler/library_runner.h"
#include "engine/skeleton/measure.h"
#include "engine/skeleton/skeleton_desc.h"
#include "engine/rig/rig.h"

namespace motionmill::io {

struct FileSourceOptions {
  std::optional<SkeletonDesc> positions_topology;  // required for .npy/.csv inputs; parent-first
  std::vector<size_t> positions_file_order;        // its joints' places in the topology file (empty: same)
  std::string topology_path;                       // for messages
  double positions_fps = 30.0;                     // positions files carry no frame rate
  std::string length_unit;                         // from the source rig, informative
  // The source's up axis (the job's source.up_axis): nullopt = guessed from each clip's
  // poses; else its axis is the skeleton's, and a negative sign turns the clip a half turn
  // so that it stands (engine/motion/world_turn.h).
  std::optional<UpAxisGuess> source_up;
};

class FileClipSource final : public ClipSource {
 public:
  // `files` in the job's order (sorted); indices are positions in this list.
  static Result<FileClipSource> create(std::vector<std::string> files, FileSourceOptions options);

  const std::vector<ClipTask>& tasks() const override { return tasks_; }
  Result<LoadedClip> load(const ClipTask& task) const override;

  // Keeps only the tasks for which keep(index) is true (sharding); indices are kept.
  void filter(const std::function<bool(size_t)>& keep);

 private:
  std::vector<ClipTask> tasks_;
  FileSourceOptions options_;
};

// The clip name of a path: its file stem.
std::string clip_name_of(const std::string& path);

}  // namespace motionmill::io
