#include "tools/motionmill/run_support.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>

#include "io/common/text_file.h"
#include "tools/motionmill/json_writer.h"

namespace motionmill::cli {

void print_error(const Status& status) { std::cerr << status.to_string() << "\n"; }

long long peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<long long>(usage.ru_maxrss) * 1024;  // Linux reports KiB
}

std::function<void(const RunProgress&)> make_progress_printer(bool quiet) {
  if (quiet || !isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [last](const RunProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool final = p.clips_done + p.clips_skipped >= p.clips_total;
    if (!final && now - *last < std::chrono::milliseconds(200)) return;
    *last = now;
    const double fps = p.seconds > 0 ? static_cast<double>(p.frames_done) / p.seconds : 0.0;
    const size_t todo = p.clips_total - p.clips_skipped;
    const double eta = p.clips_done > 0 ? p.seconds * static_cast<double>(todo - p.clips_done) /
                                              static_cast<double>(p.clips_done)
                                        : 0.0;
    std::fprintf(stderr, "\r  clips %zu/%zu  %.0f frames/s  ETA %4.0f s  %s", p.clips_done, todo, fps, eta,
                 p.clips_failed ? ("(" + std::to_string(p.clips_failed) + " failed)").c_str() : "");
    if (final) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

void print_summary(const RunSummary& s, const std::vector<io::ClipReportRow>& rows, const std::string& archive_path,
                   bool quiet) {
  for (const io::ClipReportRow& row : rows) {
    for (const std::string& w : row.warnings) std::cerr << w << "\n";
    if (row.status == "failed") std::cerr << row.error << "\n";
  }
  if (!s.sink_error.ok()) print_error(s.sink_error);
  if (quiet) return;
  const RunProgress& p = s.progress;
  const double fps = p.seconds > 0 ? static_cast<double>(p.frames_done) / p.seconds : 0.0;
  std::fprintf(stderr, "motionmill: %zu clips: %zu complete, %zu failed, %zu already done; %lld frames in %.2f s "
               "(%.0f frames/s, %d threads) -> %s\n",
               p.clips_total, p.clips_done - p.clips_failed, p.clips_failed, p.clips_skipped, p.frames_done,
               p.seconds, fps, s.threads, archive_path.c_str());
}

Status write_report(const std::string& path, const RunSummary& s, const std::vector<io::ClipReportRow>& rows,
                    const std::string& archive_path) {
  JsonWriter j;
  j.begin_object();
  j.key("archive").value(archive_path);
  j.key("clips").begin_array();
  for (const io::ClipReportRow& r : rows) {
    j.begin_object();
    j.key("name").value(r.name);
    j.key("source").value(r.source);
    j.key("status").value(r.status);
    if (!r.error.empty()) j.key("error").value(r.error);
    j.key("frames").value(r.frames);
    j.key("seconds").begin_object();
    j.key("read").value(r.seconds.read);
    j.key("reference_fk").value(r.seconds.reference_fk);
    j.key("detect").value(r.seconds.detect);
    j.key("transfer").value(r.seconds.transfer);
    j.key("target_fk").value(r.seconds.target_fk);
    j.key("solve").value(r.seconds.solve);
    j.key("metrics").value(r.seconds.metrics);
    j.key("write").value(r.seconds.write);
    j.end_object();
    j.key("metrics").begin_object();
    for (const auto& [name, value] : r.metrics) j.key(name).value(value);
    j.end_object();
    if (!r.warnings.empty()) {
      j.key("warnings").begin_array();
      for (const std::string& w : r.warnings) j.value(w);
      j.end_array();
    }
    j.end_object();
  }
  j.end_array();
  // Failures again on their own, so a user (or a script) finds every message in one place.
  j.key("failures").begin_array();
  for (const io::ClipReportRow& r : rows) {
    if (r.status != "failed") continue;
    j.begin_object();
    j.key("name").value(r.name);
    j.key("source").value(r.source);
    j.key("error").value(r.error);
    j.end_object();
  }
  j.end_array();
  StageSeconds total;
  for (const io::ClipReportRow& r : rows) {
    total.read += r.seconds.read;
    total.reference_fk += r.seconds.reference_fk;
    total.detect += r.seconds.detect;
    total.transfer += r.seconds.transfer;
    total.target_fk += r.seconds.target_fk;
    total.solve += r.seconds.solve;
    total.metrics += r.seconds.metrics;
    total.write += r.seconds.write;
  }
  const RunProgress& p = s.progress;
  j.key("totals").begin_object();
  // Sums over clips of each stage's wall time (stages of different clips overlap when
  // several clips are in flight, so the sum can exceed the run's seconds).
  j.key("stage_seconds").begin_object();
  j.key("read").value(total.read);
  j.key("reference_fk").value(total.reference_fk);
  j.key("detect").value(total.detect);
  j.key("transfer").value(total.transfer);
  j.key("target_fk").value(total.target_fk);
  j.key("solve").value(total.solve);
  j.key("metrics").value(total.metrics);
  j.key("write").value(total.write);
  j.end_object();
  j.key("clips").value(p.clips_total);
  j.key("complete").value(p.clips_done - p.clips_failed);
  j.key("failed").value(p.clips_failed);
  j.key("skipped").value(p.clips_skipped);
  j.key("frames").value(p.frames_done);
  j.key("seconds").value(p.seconds);
  j.key("frames_per_second").value(p.seconds > 0 ? static_cast<double>(p.frames_done) / p.seconds : 0.0);
  j.key("clips_per_second").value(p.seconds > 0 ? static_cast<double>(p.clips_done) / p.seconds : 0.0);
  j.key("peak_rss_bytes").value(peak_rss_bytes());
  j.key("threads").value(s.threads);
  j.end_object();
  j.end_object();
  return io::write_file_atomic(path, j.str() + "\n");
}

}  // namespace motionmill::cli
