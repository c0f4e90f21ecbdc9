#pragma once
// The one way clips are run from the CLI: files -> FileClipSource -> RetargetPipeline ->
// ArchiveSink, on the library scheduler. `run`, `retarget` (.h5 output) and `demo` all go
// through here, so a clip gives the same bits whichever command produced it.

#include <optional>
#include <string>
#include <vector>

#include "engine/scheduler/shard.h"
#include "io/library/job_setup.h"

namespace motionmill::cli {

struct RunRequest {
  io::PreparedJob job;
  std::vector<std::string> files;
  std::string archive_path;  // .h5 archive, or a .bvh file (one clip)
  std::optional<Shard> shard;
  RunOptions run;
  std::string report_path;  // "" = no report
  bool quiet = false;
  bool offers_resume = true;  // the command has --resume (for the hint on an existing output)
};

// A request for a parsed job: its prepared pipeline, files, archive path and threads.
// Prints the error and returns nullopt when the job cannot be used (exit code 2).
std::optional<RunRequest> make_run_request(const Result<io::JobSpec>& job);

// Returns the exit code: 0 all good, 1 some clips failed, 2 usage/config/environment.
int execute_run(RunRequest& request);

}  // namespace motionmill::cli
