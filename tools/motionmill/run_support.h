#pragma once
// Pieces shared by the commands that run clips (run, retarget, demo): progress line,
// summary, JSON report, error printing.

#include <string>

#include "engine/scheduler/library_runner.h"
#include "io/library/archive_sink.h"

namespace motionmill::cli {

// Prints `status` to stderr in the user-facing form.
void print_error(const Status& status);

// A progress callback that redraws one line on stderr when it is a terminal (clips,
// frames/s, ETA) at most every 0.2 s; does nothing otherwise or when quiet.
std::function<void(const RunProgress&)> make_progress_printer(bool quiet);

// One summary line (and failures) on stderr.
void print_summary(const RunSummary& summary, const std::vector<io::ClipReportRow>& rows,
                   const std::string& archive_path, bool quiet);

// Writes the run report (per clip + totals) as JSON.
Status write_report(const std::string& path, const RunSummary& summary,
                    const std::vector<io::ClipReportRow>& rows, const std::string& archive_path);

// Peak resident memory of this process in bytes (getrusage).
long long peak_rss_bytes();

}  // namespace motionmill::cli
