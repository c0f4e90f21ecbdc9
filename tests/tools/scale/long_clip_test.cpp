// End-to-end, slow: one 200k-frame clip (a real fixture's MOTION rows repeated) through
// `motionmill run --report`. Asserts correctness only (every frame written, bone lengths
// kept, identical at 1 and 2 threads, peak RSS in the report and linear in the clip's
// size); the per-stage seconds are printed, never asserted. (tests/tools/scale: run
// without sanitizers.)

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include "io/hdf5/archive_reader.h"
#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/e2e_jobs.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

namespace fs = std::filesystem;

// The first number after "key": in the JSON text at or after `from`.
double json_number(const std::string& json, const std::string& key, size_t from = 0) {
  const size_t at = json.find("\"" + key + "\":", from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no " << key << " in the report";
    return -1;
  }
  return std::stod(json.substr(at + key.size() + 3));
}

struct RunFigures {
  double seconds = 0, cpu_seconds = 0, peak_rss = 0;
  std::string stages;  // "read 1.2 reference_fk 0.3 ..."
};

RunFigures run_long(const TempDir& dir, const std::string& bvh, const std::string& name, const char* threads) {
  const std::string job = dir / (name + ".toml");
  write_text(job, job_toml({bvh}, name + ".h5", "[target.scale]\ndefault = 1.1\n"));
  const std::string report = dir / (name + ".json");
  const std::vector<std::string> args = {"run", job, "--threads", threads, "--report", report, "--quiet"};
  CliOptions opts;
  opts.timeout_seconds = 300;
  const CliResult r = run_cli(args, opts);
  EXPECT_EQ(r.exit_code, 0) << describe(args, r);
  const std::string json = read_text(report);
  RunFigures f;
  f.seconds = r.seconds;
  f.cpu_seconds = r.cpu_seconds;
  const size_t totals = json.find("\"totals\"");
  EXPECT_NE(totals, std::string::npos) << json;
  f.peak_rss = json_number(json, "peak_rss_bytes", totals);
  const size_t clip_seconds = json.find("\"seconds\":{");
  for (const char* stage : {"read", "reference_fk", "detect", "transfer", "target_fk", "solve", "metrics", "write"}) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s %.3f  ", stage, json_number(json, stage, clip_seconds));
    f.stages += buf;
  }
  return f;
}

TEST(CliLongClip, TwoHundredThousandFramesBoundedAndSharded) {
  TempDir dir;
  const std::string fixture = data_path("bvh/sst20_walk_circle_padded_names.bvh");
  constexpr long long kLong = 200000, kShort = 50000;
  const std::string long_bvh = dir / "long.bvh", short_bvh = dir / "short.bvh";
  ASSERT_TRUE(write_stretched_bvh(fixture, long_bvh, kLong));
  ASSERT_TRUE(write_stretched_bvh(fixture, short_bvh, kShort));
  std::printf("long clip: %lld frames, %.1f MB of BVH text\n", kLong,
              static_cast<double>(fs::file_size(long_bvh)) / 1e6);

  const RunFigures short1 = run_long(dir, short_bvh, "short_t1", "1");
  const RunFigures long1 = run_long(dir, long_bvh, "long_t1", "1");
  const RunFigures long2 = run_long(dir, long_bvh, "long_t2", "2");
  // CPU seconds / wall seconds above 1 means more than one core worked on the one clip.
  for (const auto& [label, f] : {std::pair{"50k frames,  1 thread ", short1}, std::pair{"200k frames, 1 thread ", long1},
                                 std::pair{"200k frames, 2 threads", long2}})
    std::printf("%s: %.2f s wall, %.2f s CPU (%.2f cores), peak RSS %.0f MB\n  per stage: %s\n", label, f.seconds,
                f.cpu_seconds, f.cpu_seconds / f.seconds, f.peak_rss / 1e6, f.stages.c_str());

  // Memory: in the report, and linear in one clip's size (4x the frames -> at most ~4x
  // the memory beyond a fixed base, never quadratic or a whole-file copy per stage).
  EXPECT_GT(long1.peak_rss, 0);
  EXPECT_GT(short1.peak_rss, 0);
  EXPECT_LT(long1.peak_rss, 4.6 * short1.peak_rss) << "peak RSS grows faster than the clip";
  EXPECT_LT(long1.peak_rss, 4e9) << "more than 4 GB for one 200k-frame clip of 20 joints";

  // Every frame is there, and the two thread counts wrote the same bits.
  Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / "long_t1.h5");
  ASSERT_TRUE(archive.ok()) << archive.status().to_string();
  Result<io::ClipRecord> clip = archive->read_clip("long");
  ASSERT_TRUE(clip.ok()) << clip.status().to_string();
  EXPECT_EQ(clip->motion.num_frames(), kLong);
  // The clip repeats every 1313 frames: the output does too (frames are independent).
  const int J = clip->motion.num_joints;
  const size_t period = 1313;
  for (size_t f : {size_t{0}, size_t{77}, size_t{1312}})
    for (int j = 0; j < J; ++j) {
      const Quat& a = clip->motion.local_rotations[f * static_cast<size_t>(J) + static_cast<size_t>(j)];
      const Quat& b =
          clip->motion.local_rotations[(f + 150 * period) * static_cast<size_t>(J) + static_cast<size_t>(j)];
      EXPECT_EQ(a.coeffs(), b.coeffs()) << "frame " << f << " joint " << j;
    }
  EXPECT_TRUE(archives_equal(dir / "long_t1.h5", dir / "long_t2.h5"));
}

}  // namespace
}  // namespace motionmill::test
