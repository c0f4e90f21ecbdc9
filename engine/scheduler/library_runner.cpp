#include "engine/scheduler/library_runner.h"

#include <tbb/info.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <exception>
#include <optional>

namespace motionmill {

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, tbb::info::default_concurrency());
}

namespace {

// The item moving through the pipeline. Exactly one of loaded / outcome is in use per stage.
struct Item {
  ClipTask task;
  std::optional<LoadedClip> loaded;
  ClipOutcome outcome;
};

Status exception_status(const char* stage) {
  try {
    throw;
  } catch (const std::exception& e) {
    return error(ErrorCode::kInternal, std::string(stage) + " failed: " + e.what());
  } catch (...) {
    return error(ErrorCode::kInternal, std::string(stage) + " failed with an unknown exception");
  }
}

}  // namespace

RunSummary run_library(const ClipSource& source, const ClipProcessor& processor, ClipSink& sink,
                       const RunOptions& options) {
  RunSummary summary;
  summary.threads = resolve_threads(options.threads);
  const std::vector<ClipTask>& tasks = source.tasks();
  summary.progress.clips_total = tasks.size();
  const size_t tokens = static_cast<size_t>(options.max_in_flight > 0 ? options.max_in_flight
                                                                       : 2 * summary.threads);
  const auto start = std::chrono::steady_clock::now();
  std::atomic<bool> stop{false};
  size_t next = 0;

  tbb::task_arena arena(summary.threads);
  arena.execute([&] {
    tbb::parallel_pipeline(
        tokens,
        tbb::make_filter<void, Item*>(
            tbb::filter_mode::serial_in_order,
            [&](tbb::flow_control& fc) -> Item* {
              while (next < tasks.size() && !stop.load()) {
                const ClipTask& task = tasks[next++];
                if (sink.has_clip(task)) {
                  ++summary.progress.clips_skipped;
                  continue;
                }
                Item* item = new Item;
                item->task = task;
                return item;
              }
              fc.stop();
              return nullptr;
            }) &
            tbb::make_filter<Item*, Item*>(
                tbb::filter_mode::parallel,
                [&](Item* item) -> Item* {
                  item->outcome.task = item->task;
                  if (stop.load()) {
                    item->outcome.error = error(ErrorCode::kInternal, "not run: the job stopped early");
                    return item;
                  }
                  const auto t0 = std::chrono::steady_clock::now();
                  try {
                    Result<LoadedClip> loaded = source.load(item->task);
                    if (loaded.ok()) {
                      item->loaded.emplace(std::move(loaded).value());
                      item->loaded->seconds_read = seconds_since(t0);
                    } else {
                      item->outcome.error = std::move(loaded).take_status();
                    }
                  } catch (...) {
                    item->outcome.error = exception_status("reading");
                  }
                  return item;
                }) &
            tbb::make_filter<Item*, Item*>(
                tbb::filter_mode::parallel,
                [&](Item* item) -> Item* {
                  if (!item->loaded) return item;
                  const double read_seconds = item->loaded->seconds_read;
                  item->outcome.warnings = item->loaded->warnings;
                  try {
                    Result<ProcessedClip> done = processor.process(std::move(*item->loaded));
                    if (done.ok()) {
                      item->outcome.clip = std::move(done).value();
                      item->outcome.clip.seconds.read = read_seconds;
                      // The processor's warnings begin with the reader's and add its own.
                      item->outcome.warnings = std::move(item->outcome.clip.warnings);
                    } else {
                      item->outcome.error = std::move(done).take_status();
                    }
                  } catch (...) {
                    item->outcome.error = exception_status("processing");
                  }
                  item->loaded.reset();
                  return item;
                }) &
            tbb::make_filter<Item*, void>(
                tbb::filter_mode::serial_in_order, [&](Item* item) {
                  std::unique_ptr<Item> owned(item);
                  const long long frames = owned->outcome.error.ok() ? owned->outcome.clip.motion.num_frames() : 0;
                  if (!summary.sink_error.ok()) return;  // the run is stopping; drop the rest
                  Result<ClipSink::Written> written = sink.write(std::move(owned->outcome));
                  if (!written.ok()) {
                    summary.sink_error = std::move(written).take_status();
                    stop.store(true);
                    return;
                  }
                  const bool failed = *written == ClipSink::Written::kFailed;
                  ++summary.progress.clips_done;
                  if (!failed) summary.progress.frames_done += frames;
                  if (failed) {
                    ++summary.progress.clips_failed;
                    if (options.fail_fast) stop.store(true);
                  }
                  summary.progress.seconds = seconds_since(start);
                  if (options.on_progress) options.on_progress(summary.progress);
                }));
  });
  summary.progress.seconds = seconds_since(start);
  summary.stopped_early = stop.load();
  return summary;
}

}  // namespace motionmill
