#include "engine/scheduler/library_runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <stdexcept>

#include "engine/scheduler/shard.h"

namespace motionmill {
namespace {

// A source of `n` one-joint clips; clip i has i+1 frames. Names listed in `bad` fail to
// load, names in `throwing` throw from the processor.
class FakeSource : public ClipSource {
 public:
  explicit FakeSource(size_t n) {
    for (size_t i = 0; i < n; ++i) tasks_.push_back({i, "clip" + std::to_string(i), "c" + std::to_string(i) + ".bvh"});
    SkeletonDesc d;
    d.joints = {{"root", "", Vec3::Zero(), {}}};
    skeleton_ = std::move(build_skeleton(d)).value();
  }
  const std::vector<ClipTask>& tasks() const override { return tasks_; }
  Result<LoadedClip> load(const ClipTask& task) const override {
    if (bad.count(task.name)) return error(ErrorCode::kParse, "bad clip", ErrorContext{task.source, 3, 0, {}, {}, {}, -1});
    LoadedClip c;
    c.task = task;
    c.skeleton = skeleton_;
    c.motion = make_rest_motion(skeleton_, static_cast<long long>(task.index + 1), 30);
    return c;
  }
  std::set<std::string> bad;

 private:
  std::vector<ClipTask> tasks_;
  Skeleton skeleton_;
};

class FakeProcessor : public ClipProcessor {
 public:
  Result<ProcessedClip> process(LoadedClip&& clip) const override {
    const int now = ++alive;
    int seen = max_alive.load();
    while (now > seen && !max_alive.compare_exchange_weak(seen, now)) {}
    if (throwing.count(clip.task.name)) {
      --alive;
      throw std::runtime_error("boom");
    }
    ProcessedClip out;
    out.task = clip.task;
    out.motion = std::move(clip.motion);
    --alive;
    return out;
  }
  std::set<std::string> throwing;
  mutable std::atomic<int> alive{0}, max_alive{0};
};

class RecordingSink : public ClipSink {
 public:
  bool has_clip(const ClipTask& task) const override { return done.count(task.name) > 0; }
  Result<Written> write(ClipOutcome&& outcome) override {
    order.push_back(outcome.task.index);
    if (!outcome.error.ok()) {
      errors.push_back(outcome.error.to_string());
      return Written::kFailed;
    }
    return refuse.count(outcome.task.index) ? Written::kFailed : Written::kComplete;
  }
  std::set<size_t> refuse;  // clips this sink records as failed although they came complete
  std::set<std::string> done;
  std::vector<size_t> order;
  std::vector<std::string> errors;
};

TEST(LibraryRunner, WritesEveryClipInListOrderAtAnyThreadCount) {
  for (int threads : {1, 2, 4}) {
    FakeSource source(40);
    FakeProcessor processor;
    RecordingSink sink;
    RunOptions options;
    options.threads = threads;
    const RunSummary summary = run_library(source, processor, sink, options);
    ASSERT_EQ(sink.order.size(), 40u);
    for (size_t i = 0; i < 40; ++i) EXPECT_EQ(sink.order[i], i) << "threads " << threads;
    EXPECT_EQ(summary.progress.clips_done, 40u);
    EXPECT_EQ(summary.progress.frames_done, 40 * 41 / 2);
    EXPECT_EQ(summary.threads, threads);
  }
}

TEST(LibraryRunner, IsolatesFailuresAndExceptions) {
  FakeSource source(10);
  source.bad = {"clip3"};
  FakeProcessor processor;
  processor.throwing = {"clip7"};
  RecordingSink sink;
  const RunSummary summary = run_library(source, processor, sink, {});
  EXPECT_EQ(sink.order.size(), 10u);
  EXPECT_EQ(summary.progress.clips_failed, 2u);
  ASSERT_EQ(sink.errors.size(), 2u);
  EXPECT_EQ(sink.errors[0], "c3.bvh:3: error: bad clip");
  EXPECT_NE(sink.errors[1].find("processing failed: boom"), std::string::npos);
}

// A clip that came complete but that the sink refuses (the archive cannot hold it, e.g. no
// frames) counts as failed, and its frames as not done: the summary and the exit code say so.
TEST(LibraryRunner, AClipTheSinkRefusesCountsAsFailed) {
  FakeSource source(10);
  FakeProcessor processor;
  RecordingSink sink;
  sink.refuse = {4};
  const RunSummary summary = run_library(source, processor, sink, {});
  EXPECT_EQ(sink.order.size(), 10u);
  EXPECT_EQ(summary.progress.clips_done, 10u);
  EXPECT_EQ(summary.progress.clips_failed, 1u);
  EXPECT_EQ(summary.progress.frames_done, 10 * 11 / 2 - 5);  // clip 4 has 5 frames
}

TEST(LibraryRunner, SkipsClipsTheSinkHasAndStopsOnFailFast) {
  FakeSource source(10);
  FakeProcessor processor;
  RecordingSink sink;
  sink.done = {"clip0", "clip5"};
  RunSummary summary = run_library(source, processor, sink, {});
  EXPECT_EQ(sink.order.size(), 8u);
  EXPECT_EQ(summary.progress.clips_skipped, 2u);

  FakeSource source2(50);
  source2.bad = {"clip2"};
  RecordingSink sink2;
  RunOptions options;
  options.fail_fast = true;
  options.threads = 1;
  summary = run_library(source2, processor, sink2, options);
  EXPECT_TRUE(summary.stopped_early);
  EXPECT_LT(sink2.order.size(), 50u);
}

TEST(LibraryRunner, BoundsClipsInFlight) {
  FakeSource source(200);
  FakeProcessor processor;
  RecordingSink sink;
  RunOptions options;
  options.threads = 2;
  options.max_in_flight = 3;
  (void)run_library(source, processor, sink, options);
  EXPECT_LE(processor.max_alive.load(), 3);
  EXPECT_EQ(sink.order.size(), 200u);
}

TEST(LibraryRunner, StopsWhenTheSinkFails) {
  class FailingSink : public RecordingSink {
   public:
    Result<Written> write(ClipOutcome&& outcome) override {
      if (outcome.task.index == 4) return error(ErrorCode::kIo, "disk full");
      return RecordingSink::write(std::move(outcome));
    }
  };
  FakeSource source(30);
  FakeProcessor processor;
  FailingSink sink;
  const RunSummary summary = run_library(source, processor, sink, {});
  EXPECT_FALSE(summary.sink_error.ok());
  EXPECT_EQ(sink.order.size(), 4u);
}

const char* fake_env(const char* name) {
  const std::string n = name;
  if (n == "SLURM_ARRAY_TASK_ID") return "5";
  if (n == "SLURM_ARRAY_TASK_COUNT") return "4";
  if (n == "SLURM_ARRAY_TASK_MIN") return "2";
  return nullptr;
}
const char* mpi_env(const char* name) {
  const std::string n = name;
  if (n == "OMPI_COMM_WORLD_RANK") return "1";
  if (n == "OMPI_COMM_WORLD_SIZE") return "2";
  return nullptr;
}
const char* no_env(const char*) { return nullptr; }

TEST(Shard, ParsesFlagEnvironmentAndArchiveNames) {
  ASSERT_TRUE(parse_shard("1/4").ok());
  EXPECT_EQ(parse_shard("1/4")->index, 1);
  EXPECT_EQ(parse_shard("1/4")->count, 4);
  EXPECT_FALSE(parse_shard("4/4").ok());
  EXPECT_FALSE(parse_shard("x/4").ok());
  EXPECT_FALSE(parse_shard("1").ok());
  std::string from;
  auto s = shard_from_environment(&fake_env, &from);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->index, 3);
  EXPECT_EQ(s->count, 4);
  EXPECT_EQ(from, "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT");
  s = shard_from_environment(&mpi_env);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->index, 1);
  EXPECT_FALSE(shard_from_environment(&no_env).has_value());
  EXPECT_EQ(shard_archive_path("out/result.h5", {1, 4}), "out/result.shard-1-of-4.h5");
  EXPECT_EQ(shard_archive_path("a.b/result", {0, 2}), "a.b/result.shard-0-of-2");
  const Shard shard{1, 3};
  EXPECT_TRUE(shard.contains(4));
  EXPECT_FALSE(shard.contains(5));
}

}  // namespace
}  // namespace motionmill
