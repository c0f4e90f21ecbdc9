// End-to-end, slow: kill -9 a running job and resume it; the result equals an
// uninterrupted run, dataset by dataset. (tests/tools/scale: run without sanitizers.)

#include <signal.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <thread>

#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/e2e_jobs.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

namespace fs = std::filesystem;

constexpr int kCopies = 40;

// Clips complete in an archive file (a killed run's .partial included), counted by
// `motionmill inspect` in its own process: a kill -9 can land while HDF5 writes metadata
// and leave a .partial that HDF5 cannot read, and reading such a file can crash HDF5.
// nullopt: the file cannot be read (inspect failed or crashed).
std::optional<size_t> count_complete(const std::string& path) {
  const CliResult r = run_cli({"inspect", path});
  if (r.exit_code != 0) return std::nullopt;
  size_t complete = 0;
  const std::string mark = ": status complete";
  for (size_t at = r.out.find(mark); at != std::string::npos; at = r.out.find(mark, at + 1)) ++complete;
  return complete;
}

TEST(CliKillResume, ResumeAfterKill9EqualsUninterruptedRun) {
  TempDir dir;
  fs::create_directories(dir / "clips");
  const std::string fixture = data_path("bvh/cmu_12_01_walk_cgspeed.bvh");
  for (int i = 0; i < kCopies; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "clips/walk_%02d.bvh", i);
    fs::copy_file(fixture, dir / name);
  }
  const std::string tables = "[target.scale]\ndefault = 1.1\narms = 1.2\n[contacts]\nfeet = true\n";
  const std::string rig = "rig = " + toml_quote(source_path("configs/rigs/cmu.toml")) + "\n";
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({"clips/*.bvh"}, "out/lib.h5", tables, rig));
  const std::string reference_job = dir / "reference.toml";
  write_text(reference_job, job_toml({"clips/*.bvh"}, "ref/lib.h5", tables, rig));

  // Uninterrupted (and its duration, to know when to kill).
  const std::vector<std::string> ref_args = {"run", reference_job, "--threads", "2", "--quiet"};
  const CliResult ref = run_cli(ref_args);
  ASSERT_EQ(ref.exit_code, 0) << describe(ref_args, ref);
  ASSERT_EQ(count_complete(dir / "ref/lib.h5"), std::optional<size_t>(kCopies));
  std::printf("uninterrupted run of %d clips: %.2f s\n", kCopies, ref.seconds);

  // Kill -9 once at least one clip is complete and not all are; try a few kill times.
  const std::string partial = dir / "out/lib.h5.partial";
  size_t done_at_kill = 0;
  for (double fraction : {0.5, 0.3, 0.7, 0.15, 0.85, 0.1, 0.05, 0.2}) {
    std::error_code ec;
    fs::remove_all(dir / "out", ec);
    CliProcess p = start_cli({"run", job, "--threads", "2", "--quiet"}, {}, dir.path());
    const auto kill_at = p.start + std::chrono::duration<double>(fraction * ref.seconds);
    // Until the kill time with the .partial there; stop waiting if the run has already
    // finished (its final archive exists).
    while ((std::chrono::steady_clock::now() < kill_at || !fs::exists(partial)) && !fs::exists(dir / "out/lib.h5")) {
      if (std::chrono::steady_clock::now() > p.start + std::chrono::duration<double>(2 * ref.seconds + 10)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ::kill(p.pid, SIGKILL);
    const CliResult killed = finish_cli(p, 30);
    if (killed.signal != SIGKILL) {
      // The run ended before the kill (this run was faster than the timed one, e.g. the
      // timed one shared the cores with other tests): try an earlier kill.
      ASSERT_EQ(killed.exit_code, 0) << "the run failed: " << killed.err;
      std::printf("run finished before the kill at %.0f%%; trying another time\n", 100 * fraction);
      done_at_kill = 0;
      continue;
    }
    const std::optional<size_t> done = count_complete(partial);
    if (!done) {
      // The kill landed in a metadata write (ArchiveResume.RedoesTheClipsOfAPartialWhose
      // ClipsGroupIsDamaged covers the resume of such a file): try another time.
      std::printf("killed at %.0f%%: the .partial is unreadable; trying another time\n", 100 * fraction);
      done_at_kill = 0;
      continue;
    }
    done_at_kill = *done;
    std::printf("killed at %.0f%% (%.2f s): %zu of %d clips complete in the .partial\n", 100 * fraction,
                killed.seconds, done_at_kill, kCopies);
    if (done_at_kill >= 1 && done_at_kill < static_cast<size_t>(kCopies)) break;
  }
  ASSERT_GE(done_at_kill, 1u);
  ASSERT_LT(done_at_kill, static_cast<size_t>(kCopies));
  EXPECT_FALSE(fs::exists(dir / "out/lib.h5")) << "a killed run must not leave a final archive";

  // A plain rerun refuses to touch the leftover work.
  const std::vector<std::string> plain = {"run", job, "--quiet"};
  const CliResult refused = run_cli(plain);
  EXPECT_EQ(refused.exit_code, 2) << describe(plain, refused);
  EXPECT_NE(refused.err.find("lib.h5.partial"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--resume"), std::string::npos) << refused.err;
  EXPECT_EQ(count_complete(partial), std::optional<size_t>(done_at_kill)) << "the refused rerun changed the partial";

  // Resume: the finished clips are kept, the rest redone; the result equals the reference.
  const std::vector<std::string> resume = {"run", job, "--resume", "--threads", "2"};
  const CliResult resumed = run_cli(resume);
  ASSERT_EQ(resumed.exit_code, 0) << describe(resume, resumed);
  EXPECT_NE(resumed.err.find(std::to_string(done_at_kill) + " already done"), std::string::npos) << resumed.err;
  EXPECT_FALSE(fs::exists(partial));
  EXPECT_TRUE(archives_equal(dir / "ref/lib.h5", dir / "out/lib.h5"));

  // A finished archive: a plain rerun refuses; --resume has nothing to do; --overwrite redoes.
  const CliResult again = run_cli(plain);
  EXPECT_EQ(again.exit_code, 2) << describe(plain, again);
  EXPECT_NE(again.err.find("lib.h5"), std::string::npos) << again.err;
  const CliResult nothing = run_cli({"run", job, "--resume"});
  EXPECT_EQ(nothing.exit_code, 0) << nothing.err;
  EXPECT_NE(nothing.err.find(std::to_string(kCopies) + " already done"), std::string::npos) << nothing.err;
  EXPECT_TRUE(archives_equal(dir / "ref/lib.h5", dir / "out/lib.h5"));
}

}  // namespace
}  // namespace motionmill::test
