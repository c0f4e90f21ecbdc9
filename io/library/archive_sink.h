#pragma once
// ArchiveSink: the scheduler's ClipSink writing an HDF5 archive (schema v1) and, when
// asked, one BVH per clip. It also keeps the per-clip rows of the run report. Called by
// the scheduler's single writer stage only.

#include <optional>
#include <string>
#include <vector>

#include "engine/scheduler/library_runner.h"
#include "io/hdf5/archive_writer.h"

namespace motionmill::io {

struct ClipReportRow {
  std::string name, source, status;  // status: "complete" | "failed" | "skipped"
  std::string error;
  long long frames = 0;
  StageSeconds seconds;
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::string> warnings;
};

struct ArchiveSinkOptions {
  bool positions = true;
  std::string bvh_dir;      // non-empty: also write <bvh_dir>/<clip>.bvh
  std::string config_hash;
};

class ArchiveSink final : public ClipSink {
 public:
  ArchiveSink(ArchiveWriter writer, ArchiveSinkOptions options);

  bool has_clip(const ClipTask& task) const override;
  Result<Written> write(ClipOutcome&& outcome) override;

  // Closes the archive (rename into place). Call once after the run.
  Status close();

  const std::vector<ClipReportRow>& rows() const { return rows_; }
  const ArchiveWriter& writer() const { return writer_; }

 private:
  ArchiveWriter writer_;
  ArchiveSinkOptions options_;
  std::vector<ClipReportRow> rows_;
};

// The archive record of a processed clip; takes its arrays (no copy of [F x J] data).
ClipRecord to_clip_record(ProcessedClip&& clip, bool positions, const std::string& config_hash);

}  // namespace motionmill::io
