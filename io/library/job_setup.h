#pragma once
// From a parsed job config (io/config) to the engine's pipeline options and the io-side
// source/archive settings: loads the rigs, the target model (BVH hierarchy, skeleton file
// or scale factors) and the positions topology; turns config strings into engine enums.
// Shared by `motionmill run` and `motionmill retarget --config`.

#include "engine/pipeline/clip_pipeline.h"
#include "io/config/job_config.h"
#include "io/hdf5/archive_writer.h"
#include "io/library/archive_sink.h"
#include "io/library/file_clip_source.h"

namespace motionmill::io {

struct PreparedJob {
  PipelineOptions pipeline;
  FileSourceOptions source;
  ArchiveOptions archive;
  ArchiveSinkOptions sink;
};

Result<PreparedJob> prepare_job(const JobSpec& job);

// The target part alone (also used when the command line gives the target).
Result<TargetSpecification> load_target(const TargetSpec& target, const std::optional<Rig>& source_rig);

}  // namespace motionmill::io
