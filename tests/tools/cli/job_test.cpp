// End-to-end: `motionmill run` over real fixtures, from the outside (the CLI as a child
// process, archives read back with io::ArchiveReader).

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "io/hdf5/archive_reader.h"
#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/e2e_jobs.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

namespace fs = std::filesystem;

// Every valid fixture, one job, a scaled target: one complete clip per file, and each clip
// is the bits `motionmill retarget FILE --config JOB` writes for that file alone.
TEST(CliJob, EveryFixtureMatchesRetargetOfTheSameFile) {
  TempDir dir;
  const std::vector<std::string> files = valid_bvh_fixtures();
  ASSERT_GE(files.size(), 15u);
  const std::string job = dir / "job.toml";
  write_text(job, job_toml(files, "out/all.h5", "[target.scale]\ndefault = 1.1\n"));
  const std::vector<std::string> args = {"run", job, "--threads", "2"};
  const CliResult run = run_cli(args);
  ASSERT_EQ(run.exit_code, 0) << describe(args, run);

  Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / "out/all.h5");
  ASSERT_TRUE(archive.ok()) << archive.status().to_string();
  EXPECT_TRUE(archive->failures().empty());
  std::vector<std::string> stems;
  for (const std::string& f : files) stems.push_back(fs::path(f).stem().string());
  std::sort(stems.begin(), stems.end());
  ASSERT_EQ(archive->clip_names(), stems);

  for (const std::string& file : files) {
    const std::string stem = fs::path(file).stem().string();
    SCOPED_TRACE(stem);
    Result<io::ClipRecord> clip = archive->read_clip(stem);
    ASSERT_TRUE(clip.ok()) << clip.status().to_string();
    EXPECT_EQ(clip->status, "complete");
    EXPECT_GT(clip->motion.num_frames(), 0);
    EXPECT_FALSE(clip->positions.empty());
    Result<Skeleton> target = archive->read_skeleton(clip->skeleton);
    ASSERT_TRUE(target.ok()) << target.status().to_string();
    EXPECT_EQ(clip->motion.num_joints, target->num_joints());

    const std::string single = dir / ("single/" + stem + ".h5");
    const std::vector<std::string> rargs = {"retarget", file, "-o", single, "--config", job, "--quiet"};
    const CliResult r = run_cli(rargs);
    ASSERT_EQ(r.exit_code, 0) << describe(rargs, r);
    Result<io::ArchiveReader> one = io::ArchiveReader::open(single);
    ASSERT_TRUE(one.ok()) << one.status().to_string();
    ASSERT_EQ(one->clip_names(), std::vector<std::string>{stem});
    Result<io::ClipRecord> same = one->read_clip(stem);
    ASSERT_TRUE(same.ok()) << same.status().to_string();
    EXPECT_EQ(clip_difference(*clip, *same), "") << describe(rargs, r);
    EXPECT_EQ(clip->skeleton, same->skeleton);
  }
}

// The scale really applies: every bone of the target is 1.1x the reference's bone, in
// the archive's skeleton (float32 offsets).
TEST(CliJob, ScaledTargetSkeletonIsTheReferenceTimesTheFactor) {
  TempDir dir;
  const std::string file = data_path("bvh/cmu_12_01_walk_cgspeed.bvh");
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({file}, "out.h5", "[target.scale]\ndefault = 1.1\n"));
  const std::vector<std::string> args = {"run", job};
  const CliResult run = run_cli(args);
  ASSERT_EQ(run.exit_code, 0) << describe(args, run);
  Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / "out.h5");
  ASSERT_TRUE(archive.ok());
  Result<io::ClipRecord> clip = archive->read_clip("cmu_12_01_walk_cgspeed");
  ASSERT_TRUE(clip.ok()) << clip.status().to_string();
  Result<Skeleton> target = archive->read_skeleton(clip->skeleton);
  ASSERT_TRUE(target.ok());
  // Reference offsets via a retarget at scale 1.0 (same pipeline, same archive types).
  const std::string job1 = dir / "job1.toml";
  write_text(job1, job_toml({file}, "out1.h5", "[target.scale]\ndefault = 1.0\n"));
  ASSERT_EQ(run_cli({"run", job1}).exit_code, 0);
  Result<io::ArchiveReader> ref_archive = io::ArchiveReader::open(dir / "out1.h5");
  ASSERT_TRUE(ref_archive.ok());
  Result<io::ClipRecord> ref_clip = ref_archive->read_clip("cmu_12_01_walk_cgspeed");
  ASSERT_TRUE(ref_clip.ok());
  Result<Skeleton> reference = ref_archive->read_skeleton(ref_clip->skeleton);
  ASSERT_TRUE(reference.ok());
  ASSERT_EQ(reference->num_joints(), target->num_joints());
  int scaled_bones = 0;
  for (JointIndex j = 1; j < target->num_joints(); ++j) {
    const double ref_len = reference->offset(j).norm();
    if (ref_len < 1e-6) continue;
    EXPECT_NEAR(target->offset(j).norm() / ref_len, 1.1, 1e-5) << target->joint_name(j);
    ++scaled_bones;
  }
  EXPECT_GE(scaled_bones, 20);
  EXPECT_NE(clip->skeleton, ref_clip->skeleton) << "two different bodies share one archive name";
}

// A body that is the reference scaled by k moves as the reference scaled by k, wherever the
// clip starts and whatever its units: the whole world scales about its origin, the floor
// with it. The root map used to keep the first-frame pelvis and the floor where the
// reference had them: a metre body retargeted from centimetres began 100 m away and stood
// on a floor 100x too high.
TEST(CliJob, AScaledCopyOfTheReferenceMovesAsTheReferenceScaled) {
  TempDir dir;
  const std::string file = data_path("bvh/meta27_walk_clap.bvh");
  std::vector<io::ClipRecord> clips;
  for (const char* k : {"1.0", "0.01"}) {
    const std::string job = dir / (std::string("job_") + k + ".toml");
    write_text(job, job_toml({file}, std::string("out_") + k + ".h5", std::string("[target.scale]\ndefault = ") + k));
    const std::vector<std::string> args = {"run", job};
    const CliResult run = run_cli(args);
    ASSERT_EQ(run.exit_code, 0) << describe(args, run);
    Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / (std::string("out_") + k + ".h5"));
    ASSERT_TRUE(archive.ok());
    Result<io::ClipRecord> clip = archive->read_clip("meta27_walk_clap");
    ASSERT_TRUE(clip.ok()) << clip.status().to_string();
    clips.push_back(std::move(clip).value());
  }
  const io::ClipRecord &full = clips[0], &small = clips[1];
  ASSERT_EQ(full.positions.size(), small.positions.size());
  double size = 0, worst = 0;
  for (size_t i = 0; i < full.positions.size(); ++i) {
    size = std::max(size, full.positions[i].norm());
    worst = std::max(worst, (small.positions[i] - 0.01 * full.positions[i]).norm());
  }
  // float32 rounding of both archives (the old origin alone put the small body 0.99 x its
  // start away).
  EXPECT_LE(worst, 1e-6 * 0.01 * size) << "positions of the 0.01 body differ from 0.01 x the full body's";
}

// One broken file among good ones: exit 1, the broken clip under /failures with its
// file:line, every good clip complete.
TEST(CliJob, BrokenFileIsRecordedAndTheRestComplete) {
  TempDir dir;
  fs::create_directories(dir / "clips");
  const std::vector<std::string> good = {"edge_pybvh_test1_xzy_mixed_orders.bvh", "cmu_14_14_jumpingjacks_30fps_adcmu.bvh",
                                         "edge_bvhanim_test_simple_2joints.bvh"};
  for (const std::string& g : good) fs::copy_file(data_path("bvh/" + g), dir / ("clips/" + g));
  fs::copy_file(data_path("bvh/invalid/truncated_motion.bvh"), dir / "clips/broken.bvh");
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({"clips/*.bvh"}, "out.h5", "[target.scale]\ndefault = 0.9\n"));
  const std::vector<std::string> args = {"run", job, "--report", dir / "report.json"};
  const CliResult run = run_cli(args);
  ASSERT_EQ(run.exit_code, 1) << describe(args, run);
  EXPECT_NE(run.err.find("broken.bvh:20:"), std::string::npos) << run.err;

  Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / "out.h5");
  ASSERT_TRUE(archive.ok()) << archive.status().to_string();
  const std::vector<io::FailureRecord> failures = archive->failures();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].clip, "broken");
  EXPECT_NE(failures[0].error.find("broken.bvh:20:"), std::string::npos) << failures[0].error;
  EXPECT_NE(failures[0].error.find("truncated MOTION data"), std::string::npos) << failures[0].error;
  for (const std::string& g : good) {
    const std::string stem = fs::path(g).stem().string();
    Result<io::ClipRecord> clip = archive->read_clip(stem);
    ASSERT_TRUE(clip.ok()) << stem << ": " << clip.status().to_string();
    EXPECT_EQ(clip->status, "complete");
  }
  EXPECT_EQ(complete_clips(*archive).size(), good.size());

  // The report lists the failure with its message, and the totals count it.
  const std::string report = read_text(dir / "report.json");
  EXPECT_NE(report.find("\"failed\""), std::string::npos) << report;
  EXPECT_NE(report.find("broken.bvh:20:"), std::string::npos) << report;
  EXPECT_NE(report.find("\"failures\""), std::string::npos) << report;
}

// --fail-fast stops after the first failure: exit 1, and fewer clips run than listed.
TEST(CliJob, FailFastStopsAndSaysSo) {
  TempDir dir;
  fs::create_directories(dir / "clips");
  fs::copy_file(data_path("bvh/invalid/nan_value.bvh"), dir / "clips/a_broken.bvh");
  for (const char* g : {"edge_pybvh_test1_xzy_mixed_orders.bvh", "edge_pybvh_test2_crlf_yxz_space_indent.bvh"})
    fs::copy_file(data_path(std::string("bvh/") + g), dir / (std::string("clips/") + g));
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({"clips/*.bvh"}, "out.h5", "[target.scale]\ndefault = 1.2\n"));
  const std::vector<std::string> args = {"run", job, "--fail-fast", "--threads", "1"};
  const CliResult run = run_cli(args);
  EXPECT_EQ(run.exit_code, 1) << describe(args, run);
  EXPECT_NE(run.err.find("a_broken.bvh:"), std::string::npos) << run.err;
}

// Threads 1, 2 and 3 give identical archives (every dataset, value by value), on clips
// long enough to be split into several frame blocks, with contacts and constraints on.
TEST(CliJob, ThreadCountDoesNotChangeAnyDataset) {
  TempDir dir;
  const std::vector<std::string> files = {
      data_path("bvh/meta27_walk_clap.bvh"), data_path("bvh/cmu_12_01_walk_cgspeed.bvh"),
      data_path("bvh/synthetic_static_root_cmu_12_01_walk.bvh"), data_path("bvh/sst20_walk_circle_padded_names.bvh"),
      data_path("bvh/edge_pybvh_test3_crlf_60j_fingers_mixed.bvh")};
  const std::string tables =
      "[target.scale]\ndefault = 1.15\n[contacts]\nfeet = true\n"
      "[[constraint]]\nclip = \"meta27_walk_clap\"\ntype = \"floor\"\njoints = [\"LeftFoot\"]\nframes = [0, 300]\n";
  std::vector<std::string> archives;
  for (const char* threads : {"1", "2", "3"}) {
    const std::string archive = dir / (std::string("t") + threads + ".h5");
    const std::string job = dir / (std::string("job") + threads + ".toml");
    write_text(job, job_toml(files, archive, tables));
    const std::vector<std::string> args = {"run", job, "--threads", threads};
    const CliResult run = run_cli(args);
    ASSERT_EQ(run.exit_code, 0) << describe(args, run);
    archives.push_back(archive);
  }
  Result<io::ArchiveReader> first = io::ArchiveReader::open(archives[0]);
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(complete_clips(*first).size(), files.size());
  Result<io::ClipRecord> clap = first->read_clip("meta27_walk_clap");
  ASSERT_TRUE(clap.ok());
  EXPECT_GT(clap->motion.num_frames(), 512) << "the clip must span several frame blocks";
  EXPECT_FALSE(clap->constraints.empty()) << "contacts should be detected";
  EXPECT_TRUE(archives_equal(archives[0], archives[1]));
  EXPECT_TRUE(archives_equal(archives[0], archives[2]));
}

// With SOURCE_DATE_EPOCH set, a rerun of the same job gives the same bytes, at another
// thread count and with compressed chunks: `created` is that time and HDF5 stamps no
// object with the clock.
TEST(CliJob, WithSourceDateEpochARerunGivesTheSameBytes) {
  TempDir dir;
  const std::vector<std::string> files = {data_path("bvh/meta27_walk_clap.bvh"),
                                          data_path("bvh/cmu_12_01_walk_cgspeed.bvh")};
  const std::string job = dir / "job.toml";
  const std::string archive = dir / "out/a.h5";
  std::string text = job_toml(files, archive, "[target.scale]\ndefault = 1.1\n[contacts]\nfeet = true\n");
  text += "compression = 1\n";  // job_toml ends inside [output]
  write_text(job, text);
  CliOptions opts;
  opts.env["SOURCE_DATE_EPOCH"] = "1700000000";
  std::vector<std::string> bytes;
  for (const char* threads : {"1", "2"}) {
    // HDF5 object times have whole seconds: the second run must start in another second.
    if (!bytes.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    const std::vector<std::string> args = {"run", job, "--threads", threads, "--overwrite"};
    const CliResult run = run_cli(args, opts);
    ASSERT_EQ(run.exit_code, 0) << describe(args, run);
    bytes.push_back(read_text(archive));
  }
  ASSERT_GT(bytes[0].size(), 100000u);
  EXPECT_TRUE(bytes[0] == bytes[1]) << "the two archives differ";
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(archive);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  Result<std::string> created = reader->root_attribute("created");
  ASSERT_TRUE(created.ok()) << created.status().to_string();
  EXPECT_EQ(*created, "2023-11-14T22:13:20Z");
}

// A malformed SOURCE_DATE_EPOCH stops the run before it writes anything, and says why.
TEST(CliJob, AMalformedSourceDateEpochIsAnError) {
  TempDir dir;
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({data_path("bvh/cmu_12_01_walk_cgspeed.bvh")}, dir / "out/a.h5",
                           "[target.scale]\ndefault = 1.1\n"));
  for (const char* value : {"yesterday", "-5", "17e8", ""}) {
    SCOPED_TRACE(std::string("SOURCE_DATE_EPOCH='") + value + "'");
    CliOptions opts;
    opts.env["SOURCE_DATE_EPOCH"] = value;
    const std::vector<std::string> args = {"run", job};
    const CliResult run = run_cli(args, opts);
    EXPECT_NE(run.exit_code, 0) << describe(args, run);
    EXPECT_NE(run.err.find("SOURCE_DATE_EPOCH is '" + std::string(value) + "', expected whole seconds"),
              std::string::npos)
        << run.err;
    // Not the archive, nor a partial one: the output folder holds no file.
    EXPECT_TRUE(!std::filesystem::exists(dir / "out") || std::filesystem::is_empty(dir / "out"));
  }
}

// Relative paths in a job resolve against the config file, not the working directory;
// globs expand sorted; the archive stores the job text.
TEST(CliJob, RelativePathsResolveAgainstTheConfig) {
  TempDir dir;
  fs::create_directories(dir / "lib/clips");
  fs::create_directories(dir / "elsewhere");
  for (const char* g : {"edge_pybvh_test2_crlf_yxz_space_indent.bvh", "edge_pybvh_test1_xzy_mixed_orders.bvh"})
    fs::copy_file(data_path(std::string("bvh/") + g), dir / (std::string("lib/clips/") + g));
  const std::string job = dir / "lib/job.toml";
  write_text(job, job_toml({"clips/*.bvh"}, "out/lib.h5", "[target.scale]\ndefault = 1.05\n"));
  CliOptions opts;
  opts.cwd = dir / "elsewhere";
  const std::vector<std::string> args = {"run", job};
  const CliResult run = run_cli(args, opts);
  ASSERT_EQ(run.exit_code, 0) << describe(args, run);
  EXPECT_TRUE(fs::exists(dir / "lib/out/lib.h5"));
  EXPECT_FALSE(fs::exists(dir / "elsewhere/out"));
  Result<io::ArchiveReader> archive = io::ArchiveReader::open(dir / "lib/out/lib.h5");
  ASSERT_TRUE(archive.ok());
  EXPECT_EQ(archive->clip_names(),
            (std::vector<std::string>{"edge_pybvh_test1_xzy_mixed_orders", "edge_pybvh_test2_crlf_yxz_space_indent"}));
  Result<std::string> config = archive->root_attribute("job_config");
  ASSERT_TRUE(config.ok());
  EXPECT_NE(config->find("default = 1.05"), std::string::npos) << *config;
}

// Two files with one stem in one job: a clear error before anything runs.
TEST(CliJob, DuplicateClipNamesAreRefused) {
  TempDir dir;
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const std::string src = data_path("bvh/edge_bvhanim_test_simple_2joints.bvh");
  fs::copy_file(src, dir / "a/clip.bvh");
  fs::copy_file(src, dir / "b/clip.bvh");
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({"a/clip.bvh", "b/clip.bvh"}, "out.h5", "[target.scale]\ndefault = 1.1\n"));
  const std::vector<std::string> args = {"run", job};
  const CliResult run = run_cli(args);
  EXPECT_EQ(run.exit_code, 2) << describe(args, run);
  EXPECT_NE(run.err.find("clip.bvh"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
}

}  // namespace
}  // namespace motionmill::test
