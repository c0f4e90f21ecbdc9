// End-to-end: scale-out by shards (--shard K/N, launcher environments, mpirun) and merge.

#include <gtest/gtest.h>

#include <filesystem>

#include "io/hdf5/archive_reader.h"
#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/e2e_jobs.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

namespace fs = std::filesystem;

// Five small clips of four skeleton families (sorted: indices 0..4), a scaled target and
// foot contacts: shards get different skeletons, so merge must reconcile them.
class CliShards : public ::testing::Test {
 protected:
  void SetUp() override {
    files_ = {data_path("bvh/cmu_14_14_jumpingjacks_30fps_adcmu.bvh"),
              data_path("bvh/edge_pybvh_test1_xzy_mixed_orders.bvh"),
              data_path("bvh/edge_pybvh_test2_crlf_yxz_space_indent.bvh"),
              data_path("bvh/edge_pybvh_test3_crlf_60j_fingers_mixed.bvh"),
              data_path("bvh/sst20_query_5_1_3_root_offset_exp3.bvh")};
    job_ = dir_ / "job.toml";
    write_text(job_, job_toml(files_, "out/out.h5", "[target.scale]\ndefault = 1.1\n[contacts]\nfeet = true\n"));
    const std::vector<std::string> args = {"run", job_, "--quiet", "--report", dir_ / "full.json"};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    fs::rename(dir_ / "out/out.h5", full_);
  }

  std::vector<std::string> clip_names(const std::string& archive) {
    Result<io::ArchiveReader> r = io::ArchiveReader::open(archive);
    if (!r.ok()) {
      ADD_FAILURE() << r.status().to_string();
      return {};
    }
    return r->clip_names();
  }

  std::string stem(size_t i) const { return fs::path(files_[i]).stem().string(); }

  void expect_merge_equals_full(const std::vector<std::string>& shards, const std::string& merged) {
    std::vector<std::string> args = {"merge", merged};
    args.insert(args.end(), shards.begin(), shards.end());
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    EXPECT_TRUE(archives_equal(full_, merged));
  }

  TempDir dir_;
  std::vector<std::string> files_;
  std::string job_;
  std::string full_ = dir_ / "full.h5";
};

TEST_F(CliShards, FlagShardsSplitByIndexAndMergeEqualsUnsharded) {
  for (const char* k : {"0", "1"}) {
    const std::vector<std::string> args = {"run", job_, "--shard", std::string(k) + "/2", "--quiet"};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  }
  const std::string s0 = dir_ / "out/out.shard-0-of-2.h5", s1 = dir_ / "out/out.shard-1-of-2.h5";
  ASSERT_TRUE(fs::exists(s0));
  ASSERT_TRUE(fs::exists(s1));
  EXPECT_FALSE(fs::exists(dir_ / "out/out.h5"));
  EXPECT_EQ(clip_names(s0), (std::vector<std::string>{stem(0), stem(2), stem(4)}));
  EXPECT_EQ(clip_names(s1), (std::vector<std::string>{stem(1), stem(3)}));
  expect_merge_equals_full({s0, s1}, dir_ / "merged.h5");
  // Shard order on the merge command line does not matter.
  expect_merge_equals_full({s1, s0}, dir_ / "merged_reversed.h5");
}

TEST_F(CliShards, MergeRefusesToClobberAndRejectsNonArchives) {
  const std::vector<std::string> args = {"merge", full_, full_};
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << describe(args, r);
  write_text(dir_ / "junk.h5", "not hdf5");
  const std::vector<std::string> junk = {"merge", dir_ / "m.h5", dir_ / "junk.h5"};
  const CliResult j = run_cli(junk);
  EXPECT_EQ(j.exit_code, 2) << describe(junk, j);
  EXPECT_NE(j.err.find("junk.h5"), std::string::npos) << j.err;
  EXPECT_FALSE(fs::exists(dir_ / "m.h5"));
}

TEST_F(CliShards, LauncherEnvironmentGivesTheSameShards) {
  for (const char* k : {"0", "1"}) {
    ASSERT_EQ(run_cli({"run", job_, "--shard", std::string(k) + "/2", "--quiet"}).exit_code, 0);
  }
  fs::rename(dir_ / "out/out.shard-0-of-2.h5", dir_ / "flag0.h5");
  fs::rename(dir_ / "out/out.shard-1-of-2.h5", dir_ / "flag1.h5");
  struct Launcher {
    const char *rank, *size;
  };
  for (const Launcher& l : {Launcher{"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"},
                            Launcher{"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT"}, Launcher{"PMI_RANK", "PMI_SIZE"}}) {
    SCOPED_TRACE(l.rank);
    for (int k = 0; k < 2; ++k) {
      CliOptions opts;
      opts.env[l.rank] = std::to_string(k);
      opts.env[l.size] = "2";
      const std::vector<std::string> args = {"run", job_};
      const CliResult r = run_cli(args, opts);
      ASSERT_EQ(r.exit_code, 0) << describe(args, r);
      EXPECT_NE(r.err.find("shard " + std::to_string(k) + "/2"), std::string::npos) << r.err;
      const std::string shard = dir_ / ("out/out.shard-" + std::to_string(k) + "-of-2.h5");
      EXPECT_TRUE(archives_equal(dir_ / ("flag" + std::to_string(k) + ".h5"), shard));
      fs::remove(shard);
    }
  }
}

TEST_F(CliShards, MpirunTwoRanksThenMergeEqualsUnsharded) {
  const std::string mpirun = find_on_path("mpirun");
  if (mpirun.empty()) GTEST_SKIP() << "mpirun not found (Debian: openmpi-bin)";
  CliOptions opts;
  opts.timeout_seconds = 180;
  opts.env["OMPI_ALLOW_RUN_AS_ROOT"] = "1";
  opts.env["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1";
  // Containers often lack a usable network/shared-memory transport for Open MPI's own
  // traffic; the ranks here do not communicate, so the loopback/self transports suffice.
  opts.env["OMPI_MCA_btl"] = "self,tcp";
  opts.env["OMPI_MCA_btl_tcp_if_include"] = "lo";
  opts.env["OMPI_MCA_oob_tcp_if_include"] = "lo";
  opts.env["OMPI_MCA_plm"] = "isolated";
  const std::vector<std::string> args = {"--oversubscribe", "--allow-run-as-root", "-np", "2", MOTIONMILL_CLI_PATH,
                                         "run", job_, "--quiet", "--threads", "1"};
  CliResult r = run_program(mpirun, args, opts);
  if (r.exit_code != 0) {
    // Older Open MPI has no "isolated" launcher; retry with the default one.
    opts.env.erase("OMPI_MCA_plm");
    r = run_program(mpirun, args, opts);
  }
  ASSERT_EQ(r.exit_code, 0) << "mpirun " << describe(args, r);
  const std::string s0 = dir_ / "out/out.shard-0-of-2.h5", s1 = dir_ / "out/out.shard-1-of-2.h5";
  ASSERT_TRUE(fs::exists(s0)) << r.err;
  ASSERT_TRUE(fs::exists(s1)) << r.err;
  expect_merge_equals_full({s0, s1}, dir_ / "merged.h5");
}

}  // namespace
}  // namespace motionmill::test
