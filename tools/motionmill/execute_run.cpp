#include "tools/motionmill/execute_run.h"

#include <filesystem>
#include <iostream>

#include "io/bvh/bvh_writer.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

bool ends_with_bvh(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".bvh";
}

// `retarget IN -o OUT.bvh`: the one clip written as BVH instead of an archive.
class BvhFileSink final : public ClipSink {
 public:
  explicit BvhFileSink(std::string path) : path_(std::move(path)) {}
  bool has_clip(const ClipTask&) const override { return false; }
  Result<Written> write(ClipOutcome&& outcome) override {
    io::ClipReportRow row;
    row.name = outcome.task.name;
    row.source = outcome.task.source;
    row.warnings = std::move(outcome.warnings);
    if (!outcome.error.ok()) {
      row.status = "failed";
      row.error = outcome.error.to_string();
    } else {
      MOTIONMILL_RETURN_IF_ERROR(io::write_bvh(path_, *outcome.clip.target, outcome.clip.motion, {}));
      row.status = "complete";
      row.frames = outcome.clip.motion.num_frames();
      row.seconds = outcome.clip.seconds;
      row.metrics = outcome.clip.metrics;
    }
    const Written written = row.status == "failed" ? Written::kFailed : Written::kComplete;
    rows.push_back(std::move(row));
    return written;
  }
  std::vector<io::ClipReportRow> rows;

 private:
  std::string path_;
};

int finish(const RunSummary& summary, const std::vector<io::ClipReportRow>& rows, const Status& closed,
           const std::string& output, const RunRequest& request) {
  print_summary(summary, rows, output, request.quiet);
  if (!closed.ok()) print_error(closed);
  if (!request.report_path.empty()) {
    Status st = write_report(request.report_path, summary, rows, output);
    if (!st.ok()) {
      print_error(st);
      return 2;
    }
  }
  if (!summary.sink_error.ok() || !closed.ok()) return 2;
  return summary.progress.clips_failed > 0 || summary.stopped_early ? 1 : 0;
}

}  // namespace

std::optional<RunRequest> make_run_request(const Result<io::JobSpec>& job) {
  if (!job.ok()) {
    print_error(job.status());
    return std::nullopt;
  }
  Result<io::PreparedJob> prepared = io::prepare_job(*job);
  if (!prepared.ok()) {
    print_error(prepared.status());
    return std::nullopt;
  }
  RunRequest request;
  request.job = std::move(prepared).value();
  request.files = job->source.files;
  request.archive_path = job->output.archive;
  request.run.threads = job->threads;
  return request;
}

int execute_run(RunRequest& request) {
  Result<io::FileClipSource> source = io::FileClipSource::create(request.files, request.job.source);
  if (!source.ok()) {
    print_error(source.status());
    return 2;
  }
  std::string archive_path = request.archive_path;
  if (request.shard && request.shard->active()) {
    const Shard shard = *request.shard;
    source->filter([shard](size_t i) { return shard.contains(i); });
    archive_path = shard_archive_path(archive_path, shard);
  }
  std::error_code ec;
  const std::filesystem::path parent = std::filesystem::path(archive_path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  RetargetPipeline pipeline(request.job.pipeline);
  request.job.archive.generator = "motionmill " MOTIONMILL_VERSION;
  request.run.on_progress = make_progress_printer(request.quiet);

  if (ends_with_bvh(archive_path)) {
    BvhFileSink bvh_sink(archive_path);
    const RunSummary summary = run_library(*source, pipeline, bvh_sink, request.run);
    return finish(summary, bvh_sink.rows, Status(), archive_path, request);
  }

  Result<io::ArchiveWriter> writer = io::ArchiveWriter::create(archive_path, request.job.archive);
  if (!writer.ok()) {
    print_error(writer.status());
    // Say which flag the user needs, in the CLI's words (the archive layer says "resume").
    if (std::filesystem::exists(archive_path, ec) || std::filesystem::exists(archive_path + ".partial", ec))
      std::cerr << "motionmill: the output exists; "
                << (request.offers_resume ? "add --resume to keep its complete clips and redo the rest, or " : "")
                << "add --overwrite to replace it\n";
    return 2;
  }
  for (const std::string& w : writer->warnings()) std::cerr << w << "\n";
  io::ArchiveSink sink(std::move(writer).value(), request.job.sink);
  const RunSummary summary = run_library(*source, pipeline, sink, request.run);
  const Status closed = summary.sink_error.ok() ? sink.close() : Status();
  return finish(summary, sink.rows(), closed, archive_path, request);
}

}  // namespace motionmill::cli
