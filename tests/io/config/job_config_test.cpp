#include "io/config/job_config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "io/common/text_file.h"
#include "tests/common/test_util.h"
#include "tests/io/config/config_test_util.h"

namespace motionmill::io {
namespace {

using test::failed_at;
using test::ScratchDir;

constexpr const char* kTinyBvh = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
                                 " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";

// A job folder with clips in several layouts and the files a job may reference.
struct JobFolder {
  ScratchDir dir;
  JobFolder() {
    for (const char* f : {"clips/b.bvh", "clips/a.bvh", "clips/c.BVH", "clips/sub/d.bvh", "clips/sub/deeper/e.bvh",
                          "clips/.hidden.bvh", "target.bvh", "positions/walk.npy", "positions/run.csv"})
      dir.write(f, kTinyBvh);
    dir.write("clips/notes.txt", "not a clip");
    dir.write("rigs/cmu.toml", "name = \"cmu\"\n[map]\nHips = \"Hips\"\n");
    dir.write("rigs/robot.toml", "[[joint]]\nname = \"Hips\"\noffset = [0, 1, 0]\n");
  }
  std::string job(const std::string& text, const std::string& name = "run.toml") const { return dir.write(name, text); }
};

Result<JobSpec> parse(const std::string& text, const JobLoadOptions& options = {}) {
  return parse_job(text, "run.toml", options);
}

// Most error cases need only a valid [source]/[target] around the line under test; these
// options skip the filesystem so the line numbers below are all that matters.
JobLoadOptions no_files() {
  JobLoadOptions o;
  o.expand_files = false;
  o.require_files = false;
  return o;
}

constexpr const char* kPrelude =  // 4 lines
    "[source]\nfiles = [\"x.bvh\"]\n[target.scale]\ndefault = 1.0\n";

TEST(JobConfig, FullJobParsesIntoTheExpectedStruct) {
  JobFolder f;
  const std::string path = f.job(R"([source]
files = ["clips/*.bvh", "clips/a.bvh"]
rig = "rigs/cmu.toml"
neutral = "first_frame"

[target]
bvh = "target.bvh"
rig = "rigs/cmu.toml"
neutral = "rest"

[retarget]
rest_alignment = "none"
root_translation = [1.0, 0.5, 2]

[contacts]
feet = false
foot_height = 2.5
foot_speed = 10
pairs = [["LeftHand", "RightHand"], ["LeftFoot", "Head"]]
pair_distance = 0.25

[[constraint]]
clip = "14_01"
type = "touch"
joints = ["LeftHand", "RightHand"]
frames = [120, 135]
target = "reference"
distance = 0.0
weight = 500

[[constraint]]
type = "pin"
joints = ["LeftFoot"]
point = [1, 2.5, -3]

[[constraint]]
type = "floor"
joints = ["RightToes"]

[solver]
method = "gradient_descent"
mode = "hard"
lambda = 250.5
max_iterations = 40
tolerance = 1e-8
blend_frames = 0

[output]
archive = "out/lib.h5"
positions = false
compression = 9
bvh_dir = "bvh_out"

[job]
threads = 3
)");
  Result<JobSpec> r = load_job(path);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const JobSpec& j = *r;
  const std::string root = f.dir.str();
  EXPECT_EQ(j.path, path);
  EXPECT_EQ(j.directory, root);
  EXPECT_NE(j.text.find("threads = 3"), std::string::npos);

  EXPECT_EQ(j.source.patterns, (std::vector<std::string>{"clips/*.bvh", "clips/a.bvh"}));
  EXPECT_EQ(j.source.pattern_lines, (std::vector<int>{2, 2}));
  // Sorted, de-duplicated (a.bvh twice), no hidden file, no sub-folder (single-level *),
  // and fnmatch is case-sensitive (c.BVH is not *.bvh).
  EXPECT_EQ(j.source.files, (std::vector<std::string>{root + "/clips/a.bvh", root + "/clips/b.bvh"}));
  EXPECT_EQ(j.source.rig, root + "/rigs/cmu.toml");
  EXPECT_EQ(j.source.skeleton, "");
  EXPECT_EQ(j.source.neutral, "first_frame");

  EXPECT_EQ(j.target.bvh, root + "/target.bvh");
  EXPECT_EQ(j.target.skeleton, "");
  EXPECT_EQ(j.target.rig, root + "/rigs/cmu.toml");
  EXPECT_FALSE(j.target.has_scale);

  EXPECT_EQ(j.retarget.rest_alignment, "none");
  EXPECT_EQ(j.retarget.root_translation, "scale");
  EXPECT_EQ(j.retarget.root_scale, (std::array<double, 3>{1.0, 0.5, 2.0}));

  EXPECT_TRUE(j.contacts.enabled);
  EXPECT_FALSE(j.contacts.feet);
  EXPECT_EQ(j.contacts.foot_height, 2.5);
  EXPECT_EQ(j.contacts.foot_speed, 10.0);
  ASSERT_EQ(j.contacts.pairs.size(), 2u);
  EXPECT_EQ(j.contacts.pairs[1], (std::array<std::string, 2>{"LeftFoot", "Head"}));
  EXPECT_EQ(j.contacts.pair_distance, 0.25);

  ASSERT_EQ(j.constraints.size(), 3u);
  const ConstraintSpec& touch = j.constraints[0];
  EXPECT_EQ(touch.clip, "14_01");
  EXPECT_EQ(touch.type, "touch");
  EXPECT_EQ(touch.joints, (std::vector<std::string>{"LeftHand", "RightHand"}));
  EXPECT_TRUE(touch.has_frames);
  EXPECT_EQ(touch.first, 120);
  EXPECT_EQ(touch.last, 135);
  EXPECT_EQ(touch.target, "reference");
  EXPECT_FALSE(touch.distance_from_reference);
  EXPECT_EQ(touch.distance, 0.0);
  EXPECT_EQ(touch.weight, 500.0);
  EXPECT_EQ(touch.line, 22);
  const ConstraintSpec& pin = j.constraints[1];
  EXPECT_EQ(pin.clip, "*");
  EXPECT_FALSE(pin.has_frames);
  EXPECT_EQ(pin.point, (std::array<double, 3>{1.0, 2.5, -3.0}));
  EXPECT_EQ(pin.weight, 1000.0);
  EXPECT_EQ(pin.line, 31);
  EXPECT_EQ(j.constraints[2].type, "floor");
  EXPECT_EQ(j.constraints[2].target, "midpoint");
  EXPECT_TRUE(j.constraints[2].distance_from_reference);

  EXPECT_EQ(j.solver.method, "gradient_descent");
  EXPECT_EQ(j.solver.mode, "hard");
  EXPECT_EQ(j.solver.lambda, 250.5);
  EXPECT_EQ(j.solver.max_iterations, 40);
  EXPECT_EQ(j.solver.tolerance, 1e-8);
  EXPECT_EQ(j.solver.blend_frames, 0);

  EXPECT_EQ(j.output.archive, root + "/out/lib.h5");
  EXPECT_FALSE(j.output.positions);
  EXPECT_EQ(j.output.compression, 9);
  EXPECT_EQ(j.output.bvh_dir, root + "/bvh_out");
  EXPECT_EQ(j.threads, 3);
}

TEST(JobConfig, AbsentTablesAndKeysTakeTheDocumentedDefaults) {
  JobFolder f;
  Result<JobSpec> r = load_job(f.job("[source]\nfiles = \"clips/a.bvh\"\n[target.scale]\narms = 1.4\nLeftForeArm = 1.2\nlegs = 0.9\n"));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const JobSpec& j = *r;
  EXPECT_EQ(j.source.files, (std::vector<std::string>{f.dir.str("clips/a.bvh")}));
  EXPECT_EQ(j.source.neutral, "rest");
  EXPECT_TRUE(j.target.has_scale);
  EXPECT_EQ(j.target.scale_default, 1.0);
  // File order, not toml++'s sorted order.
  ASSERT_EQ(j.target.scale.size(), 3u);
  EXPECT_EQ(j.target.scale[0], (std::pair<std::string, double>{"arms", 1.4}));
  EXPECT_EQ(j.target.scale[1], (std::pair<std::string, double>{"LeftForeArm", 1.2}));
  EXPECT_EQ(j.target.scale[2], (std::pair<std::string, double>{"legs", 0.9}));
  EXPECT_EQ(j.target.neutral, "rest");
  EXPECT_EQ(j.retarget.rest_alignment, "bone_direction");
  EXPECT_EQ(j.retarget.root_translation, "leg_ratio");
  EXPECT_FALSE(j.contacts.enabled);
  EXPECT_TRUE(j.constraints.empty());
  EXPECT_EQ(j.solver.method, "lm");
  EXPECT_EQ(j.solver.mode, "soft");
  EXPECT_EQ(j.solver.lambda, 1000.0);
  EXPECT_EQ(j.solver.max_iterations, 100);
  EXPECT_EQ(j.solver.tolerance, 1e-6);
  EXPECT_EQ(j.solver.blend_frames, 5);
  EXPECT_EQ(j.output.archive, f.dir.str("out/result.h5"));
  EXPECT_TRUE(j.output.positions);
  EXPECT_EQ(j.output.compression, 4);
  EXPECT_EQ(j.output.bvh_dir, "");
  EXPECT_EQ(j.threads, 0);
}

TEST(JobConfig, GlobsExpandInSortedOrderAtAnyDepth) {
  JobFolder f;
  const std::string root = f.dir.str();
  const auto files_of = [&](const std::string& list) {
    Result<JobSpec> r = load_job(f.job("[source]\nfiles = [" + list + "]\n[target.scale]\n"));
    EXPECT_TRUE(r.ok()) << r.status().to_string();
    return r.ok() ? r->source.files : std::vector<std::string>{};
  };
  EXPECT_EQ(files_of("\"clips/**/*.bvh\""),
            (std::vector<std::string>{root + "/clips/a.bvh", root + "/clips/b.bvh", root + "/clips/sub/d.bvh",
                                      root + "/clips/sub/deeper/e.bvh"}));
  EXPECT_EQ(files_of("\"clips/?.bvh\""), (std::vector<std::string>{root + "/clips/a.bvh", root + "/clips/b.bvh"}));
  EXPECT_EQ(files_of("\"clips/[b-z].bvh\", \"clips/sub/*/e.bvh\""),
            (std::vector<std::string>{root + "/clips/b.bvh", root + "/clips/sub/deeper/e.bvh"}));
  EXPECT_EQ(files_of("\"clips/**\""),  // every supported file, none of notes.txt
            (std::vector<std::string>{root + "/clips/a.bvh", root + "/clips/b.bvh", root + "/clips/c.BVH",
                                      root + "/clips/sub/d.bvh", root + "/clips/sub/deeper/e.bvh"}));
}

TEST(JobConfig, RelativePathsResolveAgainstTheConfigFolder) {
  JobFolder f;
  const std::string path = f.job(
      "[source]\nfiles = [\"../clips/a.bvh\"]\nrig = \"../rigs/cmu.toml\"\n"
      "[target]\nskeleton = \"../rigs/robot.toml\"\n[output]\narchive = \"results/x.h5\"\nbvh_dir = \"../bvh\"\n",
      "jobs/nested/../job.toml");
  Result<JobSpec> r = load_job(path);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->directory, f.dir.str("jobs"));
  EXPECT_EQ(r->source.files, (std::vector<std::string>{f.dir.str("clips/a.bvh")}));
  EXPECT_EQ(r->source.rig, f.dir.str("rigs/cmu.toml"));
  EXPECT_EQ(r->target.skeleton, f.dir.str("rigs/robot.toml"));
  EXPECT_EQ(r->output.archive, f.dir.str("jobs/results/x.h5"));
  EXPECT_EQ(r->output.bvh_dir, f.dir.str("bvh"));
}

TEST(JobConfig, ShippedPositionsJobLoads) {
  const std::string path = test::data_path("configs/positions_job.toml");
  Result<JobSpec> r = load_job(path);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  ASSERT_EQ(r->source.files.size(), 2u);
  EXPECT_EQ(std::filesystem::path(r->source.files[0]).filename(), "chain5.csv");
  EXPECT_EQ(std::filesystem::path(r->source.files[1]).filename(), "chain5.npy");
  EXPECT_EQ(r->source.skeleton, std::filesystem::path(test::data_path("positions/chain5_skeleton.toml")).lexically_normal().string());
  ASSERT_EQ(r->constraints.size(), 1u);
  EXPECT_EQ(r->constraints[0].point, (std::array<double, 3>{0.5, 3.0, 0.0}));
}

TEST(JobConfig, WithoutExpansionPatternsAreKeptAndNothingIsRead) {
  Result<JobSpec> r = parse("[source]\nfiles = [\"nowhere/*.bvh\"]\n[target.scale]\n", no_files());
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->source.patterns, (std::vector<std::string>{"nowhere/*.bvh"}));
  EXPECT_TRUE(r->source.files.empty());
  JobLoadOptions cli = no_files();
  cli.require_target = false;
  EXPECT_TRUE(parse("[solver]\nlambda = 3\n", cli).ok());
}

TEST(JobConfig, PatternMatchingNothingIsAnErrorNamingItAndItsLine) {
  JobFolder f;
  const std::string path = f.job("[source]\nfiles = [\n  \"clips/a.bvh\",\n  \"clips/*.npy\",\n]\n[target.scale]\n");
  EXPECT_TRUE(failed_at(load_job(path).status(), ErrorCode::kConfig, path, 4,
                        "source.files: pattern \"clips/*.npy\" matches no .bvh, .npy or .csv file"));
  const std::string missing = f.job("[source]\nfiles = [\"clips/zz.bvh\"]\n[target.scale]\n", "m.toml");
  EXPECT_TRUE(failed_at(load_job(missing).status(), ErrorCode::kConfig, missing, 2,
                        "source.files: file not found: \"clips/zz.bvh\""));
  const std::string txt = f.job("[source]\nfiles = [\"clips/notes.txt\"]\n[target.scale]\n", "t.toml");
  EXPECT_TRUE(failed_at(load_job(txt).status(), ErrorCode::kConfig, txt, 2, "expected a .bvh, .npy or .csv file"));
  const std::string empty = f.job("[source]\nfiles = []\n[target.scale]\n", "e.toml");
  EXPECT_TRUE(failed_at(load_job(empty).status(), ErrorCode::kConfig, empty, 2, "source.files: no files or patterns given"));
}

TEST(JobConfig, PositionsInputNeedsASourceSkeleton) {
  JobFolder f;
  const std::string path = f.job("[source]\nfiles = [\"positions/*\"]\n[target.scale]\n");
  EXPECT_TRUE(failed_at(load_job(path).status(), ErrorCode::kConfig, path, 2, "needs source.skeleton"));
  const std::string ok = f.job("[source]\nfiles = [\"positions/*\"]\nskeleton = \"rigs/robot.toml\"\n[target.scale]\n", "ok.toml");
  Result<JobSpec> r = load_job(ok);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->source.files, (std::vector<std::string>{f.dir.str("positions/run.csv"), f.dir.str("positions/walk.npy")}));
}

TEST(JobConfig, ReferencedFilesMustExist) {
  JobFolder f;
  const std::string path = f.job("[source]\nfiles = [\"clips/a.bvh\"]\n[target]\nbvh = \"no_such.bvh\"\n");
  EXPECT_TRUE(failed_at(load_job(path).status(), ErrorCode::kConfig, path, 4, "target.bvh: file not found: "));
  const std::string rig = f.job("[source]\nfiles = [\"clips/a.bvh\"]\nrig = \"rigs/x.toml\"\n[target.scale]\n", "r.toml");
  EXPECT_TRUE(failed_at(load_job(rig).status(), ErrorCode::kConfig, rig, 3, "source.rig: file not found: "));
  EXPECT_TRUE(failed_at(load_job(f.dir.str("absent.toml")).status(), ErrorCode::kConfig, f.dir.str("absent.toml"), 0,
                        "cannot open"));
}

TEST(JobConfig, WrongTypeNamesTheKeyPathAndBothTypes) {
  const std::string text = std::string(kPrelude) + "[solver]\nmethod = \"lm\"\nmax_iterations = \"ten\"\n";
  EXPECT_TRUE(failed_at(parse(text, no_files()).status(), ErrorCode::kConfig, "run.toml", 7,
                        "run.toml:7:18: error: solver.max_iterations: expected integer, got string \"ten\""));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[output]\npositions = 1\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "output.positions: expected boolean, got integer 1"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solver]\nlambda = \"big\"\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "solver.lambda: expected a finite number, got string \"big\""));
  EXPECT_TRUE(failed_at(parse("solver = 3\n" + std::string(kPrelude), no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 1, "solver: expected table, got integer 3"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[contacts]\npairs = [[\"a\", 2]]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "contacts.pairs: element 0: expected a pair of joint names"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[retarget]\nroot_translation = 2\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6,
                        "retarget.root_translation: expected \"leg_ratio\", \"copy\" or an array [sx, sy, sz], got integer 2"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[retarget]\nroot_translation = [1, 2]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "expected an array of 3 numbers"));
  EXPECT_TRUE(failed_at(parse("[source]\nfiles = [\"a.bvh\", 3]\n[target.scale]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 2, "source.files: element 1: expected string, got integer 3"));
}

TEST(JobConfig, IntegersAreAcceptedWhereFloatsAreExpected) {
  Result<JobSpec> r = parse(std::string(kPrelude) + "[solver]\nlambda = 500\n[contacts]\nfoot_speed = 3\n", no_files());
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->solver.lambda, 500.0);
  EXPECT_EQ(r->contacts.foot_speed, 3.0);
}

TEST(JobConfig, NonFiniteFloatsAreRejected) {
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solver]\nlambda = nan\n", no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 6, "solver.lambda: expected a finite number, got float nan"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solver]\ntolerance = inf\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "solver.tolerance: expected a finite number, got float inf"));
}

TEST(JobConfig, UnknownKeysAreErrorsWithASuggestion) {
  const std::string text = std::string(kPrelude) + "[solver]\nlambda = 3\nlamda = 3\n";
  EXPECT_TRUE(failed_at(parse(text, no_files()).status(), ErrorCode::kConfig, "run.toml", 7,
                        "run.toml:7:1: error: unknown key \"solver.lamda\" (did you mean \"solver.lambda\"?)"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solver]\nmax_iteartions = 3\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6,
                        "unknown key \"solver.max_iteartions\" (did you mean \"solver.max_iterations\"?)"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solvr]\nlambda = 3\n", no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 5, "unknown key \"solvr\" (did you mean \"solver\"?)"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[[constraint]]\ntype = \"floor\"\njoints = [\"A\"]\nwieght = 2\n",
                              no_files())
                            .status(),
                        ErrorCode::kConfig, "run.toml", 8, "unknown key \"constraint.wieght\" (did you mean \"constraint.weight\"?)"));
  // Nothing close: list what is known instead of guessing.
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[job]\ncolour = \"red\"\n", no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 6, "unknown key \"job.colour\" (known keys: threads)"));
  // The first unknown key in file order is reported (toml++ sorts keys).
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[output]\nzzz = 1\naaa = 2\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "unknown key \"output.zzz\""));
}

TEST(JobConfig, EnumStringsListTheAllowedValues) {
  const std::string text = std::string(kPrelude) + "[retarget]\nrest_alignment = \"bone\"\n";
  EXPECT_TRUE(failed_at(parse(text, no_files()).status(), ErrorCode::kConfig, "run.toml", 6,
                        "retarget.rest_alignment: expected \"bone_direction\" or \"none\", got \"bone\""));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[solver]\nmethod = \"newton\"\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6, "solver.method: expected \"lm\" or \"gradient_descent\", got \"newton\""));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[[constraint]]\ntype = \"glue\"\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 6,
                        "constraint.type: expected \"touch\", \"pin\", \"plant\" or \"floor\", got \"glue\""));
  EXPECT_TRUE(failed_at(parse("[source]\nfiles = []\nneutral = \"first\"\n[target.scale]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 3, "source.neutral: expected \"rest\" or \"first_frame\", got \"first\""));
}

struct RangeCase {
  const char* table_and_key;  // appended after kPrelude; the bad value is on line 6
  const char* message;
};

TEST(JobConfig, OutOfRangeValuesAreRejectedAtTheirLine) {
  const RangeCase cases[] = {
      {"[output]\ncompression = 12", "output.compression: expected an integer in 0..9, got 12"},
      {"[output]\ncompression = -1", "output.compression: expected an integer in 0..9, got -1"},
      {"[solver]\nlambda = 0", "solver.lambda: expected a number > 0.0, got 0.0"},
      {"[solver]\nlambda = -2.5", "solver.lambda: expected a number > 0.0, got -2.5"},
      {"[solver]\nmax_iterations = 0", "solver.max_iterations: expected an integer >= 1, got 0"},
      {"[solver]\nmax_iterations = 99999999999", "solver.max_iterations: expected an integer <= 2147483647"},
      {"[solver]\ntolerance = 0.0", "solver.tolerance: expected a number > 0.0, got 0.0"},
      {"[solver]\nblend_frames = -1", "solver.blend_frames: expected an integer >= 0, got -1"},
      {"[job]\nthreads = -4", "job.threads: expected an integer >= 0, got -4"},
      {"[contacts]\nfoot_height = -1", "contacts.foot_height: expected a number >= 0.0, got -1.0"},
      {"[contacts]\npair_distance = -0.5", "contacts.pair_distance: expected a number >= 0.0, got -0.5"},
      {"[[constraint]]\nweight = 0\ntype = \"floor\"\njoints = [\"A\"]", "constraint.weight: expected a number > 0.0, got 0.0"},
      {"[[constraint]]\nframes = [5, 3]\ntype = \"floor\"\njoints = [\"A\"]", "constraint.frames: expected [a, b] with a <= b, got [5, 3]"},
      {"[[constraint]]\nframes = [-1, 3]\ntype = \"floor\"\njoints = [\"A\"]", "constraint.frames: first frame must be >= 0, got -1"},
      {"[[constraint]]\nframes = [1.5, 3]\ntype = \"floor\"\njoints = [\"A\"]", "constraint.frames: expected an inclusive frame span"},
      {"[[constraint]]\ndistance = -1\ntype = \"touch\"\njoints = [\"A\", \"B\"]", "constraint.distance: expected a number >= 0.0"},
  };
  for (const RangeCase& c : cases) {
    const std::string text = std::string(kPrelude) + c.table_and_key + "\n";
    EXPECT_TRUE(failed_at(parse(text, no_files()).status(), ErrorCode::kConfig, "run.toml", 6, c.message)) << c.table_and_key;
  }
  // [target.scale] factors: the prelude's scale table, with a bad factor on line 5.
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "arms = 0\n", no_files()).status(), ErrorCode::kConfig, "run.toml", 5,
                        "target.scale.arms: expected a scale factor > 0, got 0.0"));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "arms = \"long\"\n", no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 5, "target.scale.arms: expected a finite number (scale factor), got string \"long\""));
}

TEST(JobConfig, ConstraintJointCountsAndTypeSpecificKeys) {
  const RangeCase cases[] = {
      {"[[constraint]]\njoints = [\"LeftHand\"]\ntype = \"touch\"", "constraint.joints: a touch constraint takes 2 joints, got 1"},
      {"[[constraint]]\njoints = [\"A\", \"B\"]\ntype = \"pin\"\npoint = [0, 0, 0]", "constraint.joints: a pin constraint takes 1 joint, got 2"},
      {"[[constraint]]\njoints = [\"A\", \"B\"]\ntype = \"plant\"", "constraint.joints: a plant constraint takes 1 joint, got 2"},
      {"[[constraint]]\njoints = []\ntype = \"floor\"", "constraint.joints: a floor constraint takes 1 joint, got 0"},
      {"[[constraint]]\npoint = [0, 0, 0]\ntype = \"touch\"\njoints = [\"A\", \"B\"]", "constraint.point: only a pin constraint takes \"point\""},
      {"[[constraint]]\ntarget = \"midpoint\"\ntype = \"pin\"\njoints = [\"A\"]\npoint = [0, 0, 0]", "constraint.target: only a touch constraint takes \"target\""},
      {"[[constraint]]\ndistance = \"far\"\ntype = \"touch\"\njoints = [\"A\", \"B\"]", "constraint.distance: expected \"reference\", got \"far\""},
  };
  for (const RangeCase& c : cases) {
    const std::string text = std::string(kPrelude) + c.table_and_key + "\n";
    EXPECT_TRUE(failed_at(parse(text, no_files()).status(), ErrorCode::kConfig, "run.toml", 6, c.message)) << c.table_and_key;
  }
  // Missing required keys are reported at the [[constraint]] header (line 5).
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[[constraint]]\njoints = [\"A\"]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 5, "constraint: missing key \"type\""));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[[constraint]]\ntype = \"pin\"\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 5, "constraint: missing key \"joints\""));
  EXPECT_TRUE(failed_at(parse(std::string(kPrelude) + "[[constraint]]\ntype = \"pin\"\njoints = [\"A\"]\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 5, "a pin constraint needs \"point\""));
  EXPECT_TRUE(failed_at(parse("constraint = 3\n" + std::string(kPrelude), no_files()).status(), ErrorCode::kConfig,
                        "run.toml", 1, "constraint: expected [[constraint]] tables, got integer 3"));
}

TEST(JobConfig, TargetNeedsExactlyOneModel) {
  const std::string src = "[source]\nfiles = [\"x.bvh\"]\n";  // 2 lines
  EXPECT_TRUE(failed_at(parse(src + "[target]\nrig = \"r.toml\"\n", no_files()).status(), ErrorCode::kConfig, "run.toml", 3,
                        "target: expected exactly one of \"bvh\", \"skeleton\" or [target.scale], got none"));
  EXPECT_TRUE(failed_at(parse(src + "[target]\nbvh = \"t.bvh\"\nskeleton = \"s.toml\"\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 5, "got \"bvh\" and \"skeleton\""));
  EXPECT_TRUE(failed_at(parse(src + "[target]\nbvh = \"t.bvh\"\n[target.scale]\narms = 2\n", no_files()).status(),
                        ErrorCode::kConfig, "run.toml", 5, "got \"bvh\" and \"scale\""));
  EXPECT_TRUE(failed_at(parse(src, no_files()).status(), ErrorCode::kConfig, "run.toml", 0, "missing table [target]"));
  EXPECT_TRUE(failed_at(parse("[target.scale]\n").status(), ErrorCode::kConfig, "run.toml", 0, "missing table [source]"));
}

TEST(JobConfig, SyntaxErrorsCarryToml_sLineAndColumn) {
  const Status s = parse("[source]\nfiles = [\"a.bvh\"\n[target]\n", no_files()).status();
  EXPECT_TRUE(failed_at(s, ErrorCode::kConfig, "run.toml", 3, "TOML syntax"));
  EXPECT_GT(s.context().column, 0);
}

TEST(JobConfig, HashChangesWithResultSettingsOnly) {
  JobFolder f;
  const std::string base = "[source]\nfiles = [\"clips/a.bvh\"]\nrig = \"rigs/cmu.toml\"\n[target.scale]\narms = 1.4\n";
  const auto hash_of = [&](const std::string& extra, const std::string& files = "clips/a.bvh") {
    std::string text = base + extra;
    text.replace(text.find("clips/a.bvh"), 11, files);
    Result<JobSpec> r = load_job(f.job(text));
    EXPECT_TRUE(r.ok()) << r.status().to_string();
    return r.ok() ? config_hash(*r) : std::string();
  };
  const std::string h0 = hash_of("");
  EXPECT_EQ(h0.size(), 16u);
  EXPECT_EQ(h0.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(hash_of(""), h0);  // stable
  // Not results: threads, the file list, compression, archive path, bvh_dir.
  EXPECT_EQ(hash_of("[job]\nthreads = 7\n"), h0);
  EXPECT_EQ(hash_of("", "clips/*.bvh"), h0);
  EXPECT_EQ(hash_of("[output]\ncompression = 0\narchive = \"elsewhere.h5\"\nbvh_dir = \"b\"\n"), h0);
  // Results: every solver setting, constraints, retarget, scale, positions output.
  EXPECT_NE(hash_of("[solver]\nlambda = 999\n"), h0);
  EXPECT_NE(hash_of("[solver]\nmethod = \"gradient_descent\"\n"), h0);
  EXPECT_NE(hash_of("[solver]\nmax_iterations = 101\n"), h0);
  EXPECT_NE(hash_of("[solver]\nblend_frames = 4\n"), h0);
  EXPECT_NE(hash_of("[retarget]\nroot_translation = \"copy\"\n"), h0);
  EXPECT_NE(hash_of("[[constraint]]\ntype = \"floor\"\njoints = [\"LeftFoot\"]\n"), h0);
  EXPECT_NE(hash_of("[output]\npositions = false\n"), h0);
  // Explicit defaults hash like absent keys.
  EXPECT_EQ(hash_of("[solver]\nlambda = 1000\nmode = \"soft\"\n"), h0);
  // The rig's contents count, not only its path.
  f.dir.write("rigs/cmu.toml", "name = \"cmu\"\n[map]\nHips = \"Pelvis\"\n");
  EXPECT_NE(hash_of(""), h0);
}

TEST(JobConfig, SourceUpAxisAndFpsHaveDefaultsAndAreHashedOnlyWhenOtherwise) {
  JobFolder f;
  const auto job_with = [&](const std::string& source_line) {
    return load_job(f.job("[source]\nfiles = [\"clips/a.bvh\"]\n" + source_line + "[target.scale]\narms = 1.4\n"));
  };
  Result<JobSpec> plain = job_with(""), automatic = job_with("up_axis = \"auto\"\n"),
                  down = job_with("up_axis = \"-y\"\n"), z = job_with("up_axis = \"z\"\n");
  ASSERT_TRUE(plain.ok() && automatic.ok() && down.ok() && z.ok()) << down.status().to_string();
  EXPECT_EQ(plain->source.up_axis, "auto");
  EXPECT_EQ(down->source.up_axis, "-y");
  EXPECT_EQ(config_hash(*automatic), config_hash(*plain));  // archives of older jobs still resume
  EXPECT_NE(config_hash(*down), config_hash(*plain));
  EXPECT_NE(config_hash(*down), config_hash(*z));
  EXPECT_EQ(plain->source.fps, 30.0);
  Result<JobSpec> fifty = job_with("fps = 50\n"), thirty = job_with("fps = 30.0\n");
  ASSERT_TRUE(fifty.ok() && thirty.ok()) << fifty.status().to_string();
  EXPECT_EQ(fifty->source.fps, 50.0);
  EXPECT_EQ(config_hash(*thirty), config_hash(*plain));
  EXPECT_NE(config_hash(*fifty), config_hash(*plain));
  EXPECT_FALSE(job_with("fps = 0\n").ok());
  EXPECT_FALSE(job_with("fps = -25\n").ok());
  const std::string path = f.job("[source]\nfiles = []\nup_axis = \"down\"\n[target.scale]\n");
  EXPECT_TRUE(failed_at(load_job(path, no_files()).status(), ErrorCode::kConfig, path, 3,
                        "source.up_axis: expected \"auto\", \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\", got \"down\""));
}

TEST(JobConfig, DefaultTomlIsTheEmbeddedTextAndParses) {
  Result<std::string> file = read_file(test::source_path("configs/default.toml"));
  ASSERT_TRUE(file.ok()) << file.status().to_string();
  EXPECT_EQ(*file, default_job_toml()) << "configs/default.toml and io/config/default_job.cpp differ: edit both";

  JobLoadOptions opts;
  opts.expand_files = false;  // its clips are relative examples; its rig path is real
  Result<JobSpec> r = parse_job(default_job_toml(), test::source_path("configs/default.toml"), opts);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const JobSpec& j = *r;
  // Every table of DESIGN §10 is present, with the documented defaults.
  EXPECT_EQ(j.source.patterns, (std::vector<std::string>{"clips/*.bvh"}));
  EXPECT_EQ(std::filesystem::path(j.source.rig).filename(), "cmu.toml");
  EXPECT_EQ(j.source.neutral, "rest");
  EXPECT_TRUE(j.target.has_scale);
  EXPECT_EQ(j.target.scale_default, 1.0);
  EXPECT_EQ(j.target.scale.size(), 2u);
  EXPECT_EQ(j.retarget.rest_alignment, "bone_direction");
  EXPECT_EQ(j.retarget.root_translation, "leg_ratio");
  EXPECT_TRUE(j.contacts.enabled);
  EXPECT_TRUE(j.contacts.feet);
  EXPECT_EQ(j.contacts.pairs.size(), 1u);
  ASSERT_EQ(j.constraints.size(), 2u);
  EXPECT_EQ(j.constraints[0].type, "touch");
  EXPECT_EQ(j.constraints[1].type, "pin");
  const SolverSpec defaults;
  EXPECT_EQ(j.solver.method, defaults.method);
  EXPECT_EQ(j.solver.mode, defaults.mode);
  EXPECT_EQ(j.solver.lambda, defaults.lambda);
  EXPECT_EQ(j.solver.max_iterations, defaults.max_iterations);
  EXPECT_EQ(j.solver.tolerance, defaults.tolerance);
  EXPECT_EQ(j.solver.blend_frames, defaults.blend_frames);
  EXPECT_EQ(j.output.compression, 4);
  EXPECT_TRUE(j.output.positions);
  EXPECT_EQ(j.threads, 0);
  // Every key of DESIGN §10's job config appears in the reference, commented out or not.
  for (const char* key : {"files", "skeleton", "rig", "neutral", "bvh", "default", "rest_alignment", "root_translation",
                          "feet", "foot_height", "foot_speed", "pairs", "pair_distance", "clip", "type", "joints",
                          "frames", "target", "distance", "point", "weight", "method", "mode", "lambda",
                          "max_iterations", "tolerance", "blend_frames", "archive", "positions", "compression",
                          "bvh_dir", "threads"})
    EXPECT_NE(default_job_toml().find(std::string(key) + " = "), std::string::npos) << key;
}

}  // namespace
}  // namespace motionmill::io
