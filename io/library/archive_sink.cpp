#include "io/library/archive_sink.h"

#include <chrono>
#include <filesystem>

#include "io/bvh/bvh_writer.h"

namespace motionmill::io {

ClipRecord to_clip_record(ProcessedClip&& clip, bool positions, const std::string& config_hash) {
  ClipRecord r;
  r.name = clip.task.name;
  r.source = clip.task.source;
  r.source_sha256 = clip.source_sha256;
  r.skeleton = clip.skeleton_name;
  r.length_unit = clip.length_unit;
  r.up_axis = clip.target && clip.target->up_axis() == Axis::kZ ? "z" : (clip.target && clip.target->up_axis() == Axis::kX ? "x" : "y");
  r.config_hash = config_hash;
  r.motion = std::move(clip.motion);
  if (positions) r.positions = std::move(clip.positions);
  r.metrics = clip.metrics;
  r.metric_series = std::move(clip.metric_series);
  for (const ConstraintSummary& c : clip.constraints) {
    ConstraintRecord cr;
    cr.type = c.type;
    cr.joints = c.joints;
    cr.first = c.first;
    cr.last = c.last;
    cr.weight = c.weight;
    cr.attrs = c.attrs;
    cr.attrs.emplace_back("detected", c.detected ? 1.0 : 0.0);
    cr.series = c.series;
    r.constraints.push_back(std::move(cr));
  }
  return r;
}

ArchiveSink::ArchiveSink(ArchiveWriter writer, ArchiveSinkOptions options)
    : writer_(std::move(writer)), options_(std::move(options)) {}

bool ArchiveSink::has_clip(const ClipTask& task) const { return writer_.completed_clips().count(task.name) > 0; }

Result<ClipSink::Written> ArchiveSink::write(ClipOutcome&& outcome) {
  // A clip recorded under /failures: the one it came with, or the archive's refusal.
  const auto record_failure = [&](ClipReportRow& row) -> Result<Written> {
    rows_.push_back(row);
    MOTIONMILL_RETURN_IF_ERROR(writer_.write_failure({outcome.task.name, outcome.task.source, row.error}));
    return Written::kFailed;
  };
  ClipReportRow row;
  row.name = outcome.task.name;
  row.source = outcome.task.source;
  row.warnings = std::move(outcome.warnings);
  if (!outcome.error.ok()) {
    row.status = "failed";
    row.error = outcome.error.to_string();
    return record_failure(row);
  }
  const auto t0 = std::chrono::steady_clock::now();
  ProcessedClip& clip = outcome.clip;
  if (!clip.target) return error(ErrorCode::kInternal, "processed clip has no target skeleton");
  MOTIONMILL_RETURN_IF_ERROR(writer_.write_skeleton(clip.skeleton_name, *clip.target));
  const Skeleton& target = *clip.target;
  const StageSeconds seconds = clip.seconds;
  const ClipRecord record = to_clip_record(std::move(clip), options_.positions, options_.config_hash);
  Status st = writer_.write_clip(record);
  if (!st.ok()) {
    // A clip the archive refuses (bad values) is that clip's failure, not the run's.
    if (st.code() == ErrorCode::kHdf5 || st.code() == ErrorCode::kIo) return st;
    row.status = "failed";
    row.error = st.to_string();
    return record_failure(row);
  }
  if (!options_.bvh_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options_.bvh_dir, ec);
    const std::string path = options_.bvh_dir + "/" + outcome.task.name + ".bvh";
    MOTIONMILL_RETURN_IF_ERROR(write_bvh(path, target, record.motion, {}));
  }
  row.status = "complete";
  row.frames = record.motion.num_frames();
  row.seconds = seconds;
  row.metrics = record.metrics;
  row.seconds.write = seconds_since(t0);
  rows_.push_back(std::move(row));
  return Written::kComplete;
}

Status ArchiveSink::close() { return writer_.close(); }

}  // namespace motionmill::io
