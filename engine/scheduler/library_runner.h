#pragma once
// LibraryRunner: runs a clip list through read -> process -> write on oneTBB.
//   [serial]          next clip index (clips the sink already has are skipped)
//   [parallel]        source.load(task)            (parse; many clips at once)
//   [parallel]        processor.process(clip)      (may itself parallel_for over frames)
//   [serial in order] sink.write(outcome)          (one writer; clip-list order)
// At most `max_in_flight` clips are between the first and the last stage, so memory stays
// bounded however large the library is. Everything runs inside a task_arena of `threads`.
// One clip is one unit of failure: an error or exception in load/process becomes that
// clip's outcome; the run goes on (unless fail_fast).

#include <functional>
#include <memory>

#include "engine/scheduler/clip_types.h"

namespace motionmill {

class ClipSource {
 public:
  virtual ~ClipSource() = default;
  virtual const std::vector<ClipTask>& tasks() const = 0;
  // Thread-safe: called concurrently for different tasks.
  virtual Result<LoadedClip> load(const ClipTask& task) const = 0;
};

class ClipProcessor {
 public:
  virtual ~ClipProcessor() = default;
  // Thread-safe; deterministic: the result depends only on the clip, never on threads.
  virtual Result<ProcessedClip> process(LoadedClip&& clip) const = 0;
};

class ClipSink {
 public:
  virtual ~ClipSink() = default;
  // True when the clip is already complete (resume); it is then neither loaded nor written.
  virtual bool has_clip(const ClipTask& task) const = 0;
  // Called from one thread at a time, in clip-list order. A non-ok Status is an
  // environment failure (disk full): the run stops. kFailed: the clip is recorded as a
  // failure, either as it came (outcome.error) or because the sink refused it (a clip the
  // archive cannot hold), and counts as failed.
  enum class Written { kComplete, kFailed };
  virtual Result<Written> write(ClipOutcome&& outcome) = 0;
};

struct RunProgress {
  size_t clips_done = 0, clips_total = 0, clips_failed = 0, clips_skipped = 0;
  long long frames_done = 0;
  double seconds = 0;
};

struct RunOptions {
  int threads = 0;         // 0 = all cores
  int max_in_flight = 0;   // 0 = 2 x threads
  bool fail_fast = false;  // stop taking new clips after the first failure
  std::function<void(const RunProgress&)> on_progress;  // from the writer stage
};

struct RunSummary {
  RunProgress progress;
  int threads = 0;
  Status sink_error;  // an environment failure that stopped the run
  bool stopped_early = false;
};

RunSummary run_library(const ClipSource& source, const ClipProcessor& processor, ClipSink& sink,
                       const RunOptions& options);

// The thread count a RunOptions value means on this machine.
int resolve_threads(int requested);

}  // namespace motionmill
