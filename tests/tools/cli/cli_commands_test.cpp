// End-to-end: the CLI's commands, error messages and exit codes (DESIGN §10), run as a
// child process.

#include <gtest/gtest.h>

#include <map>
#include <optional>

#include <filesystem>
#include <functional>
#include <fstream>
#include <regex>

#include "engine/kinematics/fk.h"
#include "engine/motion/world_turn.h"
#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "io/bvh/bvh_writer.h"
#include "io/config/skeleton_file.h"
#include "io/hdf5/archive_reader.h"
#include "tests/engine/retarget/humanoid_fixture.h"
#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/e2e_jobs.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

namespace fs = std::filesystem;

TEST(CliErrors, UnknownConfigKeyIsExit2WithPathAndLine) {
  TempDir dir;
  const std::string job = dir / "job.toml";
  // Line 1 [source], 2 files, 3 blank, 4 [solver], 5 the typo.
  write_text(job, "[source]\nfiles = [" + toml_quote(data_path("bvh/edge_bvhanim_test_simple_2joints.bvh")) +
                      "]\n\n[solver]\ndampnig = 1.0\n[target.scale]\ndefault = 1.1\n");
  const std::vector<std::string> args = {"run", job};
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << describe(args, r);
  EXPECT_NE(r.err.find(job + ":5:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("dampnig"), std::string::npos) << r.err;
  // The same config through retarget --config: the same message.
  const std::vector<std::string> rargs = {"retarget", data_path("bvh/edge_bvhanim_test_simple_2joints.bvh"), "-o",
                                          dir / "o.h5", "--config", job};
  const CliResult rr = run_cli(rargs);
  EXPECT_EQ(rr.exit_code, 2) << describe(rargs, rr);
  EXPECT_NE(rr.err.find(job + ":5:"), std::string::npos) << rr.err;
}

TEST(CliErrors, BadUsageIsExit2) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{}, {"nonsense"}, {"run"}, {"run", "/no/such/job.toml"},
                                             {"inspect", "/no/such/file.bvh"}, {"run", "--threads", "x", "j"}}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << describe(args, r);
    EXPECT_FALSE(r.err.empty()) << describe(args, r);
  }
  TempDir dir;
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({data_path("bvh/edge_bvhanim_test_simple_2joints.bvh")}, "o.h5",
                           "[target.scale]\ndefault = 1.1\n"));
  const std::vector<std::string> bad_shard = {"run", job, "--shard", "2/2"};
  const CliResult r = run_cli(bad_shard);
  EXPECT_EQ(r.exit_code, 2) << describe(bad_shard, r);
  EXPECT_NE(r.err.find("2/2"), std::string::npos) << r.err;
}

// Every invalid fixture: exit 2, stderr names the file and the line its .expect sidecar
// gives (line 1: line number, line 2: a fragment of the message).
TEST(CliInspect, EveryInvalidBvhIsExit2WithFileAndLine) {
  int checked = 0;
  for (const auto& e : fs::directory_iterator(data_path("bvh/invalid"))) {
    if (e.path().extension() != ".bvh") continue;
    const std::string path = e.path().string();
    std::ifstream expect(e.path().parent_path() / (e.path().stem().string() + ".expect"));
    ASSERT_TRUE(expect) << "no sidecar for " << path;
    int line = 0;
    std::string fragment;
    expect >> line;
    std::getline(expect >> std::ws, fragment);
    const std::vector<std::string> args = {"inspect", path};
    const CliResult r = run_cli(args, {{}, "", 30});
    EXPECT_EQ(r.exit_code, 2) << describe(args, r);
    EXPECT_NE(r.err.find(path + ":" + std::to_string(line) + ":"), std::string::npos) << describe(args, r);
    EXPECT_NE(r.err.find(fragment), std::string::npos) << describe(args, r) << "\nexpected: " << fragment;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

// rokoko60's rest pose lies along +X; its motion stands along +Y, which inspect reports
// (the reader's guess from posed frames), with the legs' length, not the rest pose's 0.06.
TEST(CliInspect, BvhWithARestPoseAlongXShowsTheAxisItsMotionStandsOn) {
  const std::string path = data_path("bvh/rokoko60_jesse_dance_yxz_100fps.bvh");
  const std::vector<std::string> args = {"inspect", path};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_NE(r.out.find("up axis (guessed): +y\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rest pose does not stand"), std::string::npos) << r.out;
  Result<io::BvhData> bvh = io::read_bvh(path);
  ASSERT_TRUE(bvh.ok());
  EXPECT_GT(leg_length(bvh->skeleton), 0.25 * skeleton_size(bvh->skeleton));
}

TEST(CliInspect, BvhShowsJointsFramesFpsAndUpAxis) {
  const std::string path = data_path("bvh/cmu_12_01_walk_cgspeed.bvh");
  Result<io::BvhData> bvh = io::read_bvh(path);
  ASSERT_TRUE(bvh.ok());
  const std::vector<std::string> args = {"inspect", path};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_NE(r.out.find("joints: " + std::to_string(bvh->skeleton.num_joints())), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames: " + std::to_string(bvh->motion.num_frames())), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("up axis (guessed): +y"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rig (inferred from joint names): cmu (31 of 31 entries)"), std::string::npos) << r.out;
  for (JointIndex j = 0; j < bvh->skeleton.num_joints(); ++j)
    EXPECT_NE(r.out.find(bvh->skeleton.joint_name(j)), std::string::npos) << bvh->skeleton.joint_name(j);
  EXPECT_TRUE(r.err.empty()) << r.err;
}

// A skeleton file: its body, and for names of no preset the keys found in its hierarchy.
TEST(CliInspect, SkeletonFileShowsItsBodyAndTheKeysItsHierarchyGives) {
  const std::vector<std::string> args = {"inspect", source_path("configs/skeletons/smpl24.toml")};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_NE(r.out.find("skeleton file"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("joints: 24"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("humanoid (22 joints named from the hierarchy"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("LeftUpperArm=\"L_Shoulder\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("L_Elbow  offset (0.26 0 0)"), std::string::npos) << r.out;
  // A rig preset is no body: exit 2 with the file named.
  const std::vector<std::string> rig = {"inspect", source_path("configs/rigs/cmu.toml")};
  const CliResult bad = run_cli(rig);
  EXPECT_EQ(bad.exit_code, 2) << describe(rig, bad);
  EXPECT_NE(bad.err.find("cmu.toml"), std::string::npos) << bad.err;
}

// retarget -> archive; inspect lists clips, shapes and metrics; export -> BVH; inspect of
// that BVH works; the exported BVH's joint positions equal the archive's positions.
TEST(CliRoundTrip, RetargetInspectExportInspect) {
  TempDir dir;
  const std::string input = data_path("bvh/meta27_walk_clap.bvh");
  const std::string archive = dir / "clap.h5";
  const std::vector<std::string> args = {"retarget", input, "-o", archive, "--scale", "arms=1.3", "--scale",
                                         "legs=0.9", "--source-rig", source_path("configs/rigs/meta27.toml")};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);

  const CliResult inspect = run_cli({"inspect", archive});
  ASSERT_EQ(inspect.exit_code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("meta27_walk_clap"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("local_rotations"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("positions"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("max_bone_length_error="), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("status complete"), std::string::npos) << inspect.out;

  Result<io::ArchiveReader> reader = io::ArchiveReader::open(archive);
  ASSERT_TRUE(reader.ok());
  Result<io::ClipRecord> clip = reader->read_clip("meta27_walk_clap");
  ASSERT_TRUE(clip.ok()) << clip.status().to_string();
  Result<Skeleton> target = reader->read_skeleton(clip->skeleton);
  ASSERT_TRUE(target.ok());
  const std::string shape = "[" + std::to_string(clip->motion.num_frames()) + "," +
                            std::to_string(target->num_joints()) + ",4]";
  EXPECT_NE(inspect.out.find(shape), std::string::npos) << "want shape " << shape << " in\n" << inspect.out;
  EXPECT_LT(metric(*clip, "max_bone_length_error"), 1e-4 * skeleton_height(*target));

  const std::string exported = dir / "exported.bvh";
  const std::vector<std::string> eargs = {"export", archive, "-o", exported};
  const CliResult e = run_cli(eargs);
  ASSERT_EQ(e.exit_code, 0) << describe(eargs, e);
  const CliResult inspect_bvh = run_cli({"inspect", exported});
  ASSERT_EQ(inspect_bvh.exit_code, 0) << inspect_bvh.err;
  EXPECT_NE(inspect_bvh.out.find("frames: " + std::to_string(clip->motion.num_frames())), std::string::npos)
      << inspect_bvh.out;

  Result<io::BvhData> bvh = io::read_bvh(exported);
  ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
  ASSERT_EQ(bvh->skeleton.num_joints(), target->num_joints());
  ASSERT_EQ(bvh->motion.num_frames(), clip->motion.num_frames());
  const Poses poses = compute_poses(bvh->skeleton, bvh->motion);
  ASSERT_EQ(poses.positions.size(), clip->positions.size());
  const double tol = 1e-4 * skeleton_height(*target);
  double worst = 0;
  for (size_t i = 0; i < poses.positions.size(); ++i)
    worst = std::max(worst, (poses.positions[i] - clip->positions[i]).norm());
  EXPECT_LT(worst, tol) << "exported BVH vs archive positions";
  EXPECT_GT(worst, 0.0) << "float32 archive vs BVH text: some rounding is expected (the comparison ran)";
}

// Cross-rig: the re-encoded CMU jumping jacks (LeftHip names) onto the cgspeed CMU body.
TEST(CliRetarget, CrossRigOntoAnotherBvhKeepsBoneLengths) {
  TempDir dir;
  const std::string out = dir / "jj.h5";
  const std::vector<std::string> args = {"retarget",
                                         data_path("bvh/cmu_14_14_jumpingjacks_30fps_adcmu.bvh"),
                                         "-o",
                                         out,
                                         "--target-bvh",
                                         data_path("bvh/cmu_12_01_walk_cgspeed.bvh"),
                                         "--source-rig",
                                         source_path("configs/rigs/cmu_adcmu.toml"),
                                         "--target-rig-map",
                                         source_path("configs/rigs/cmu.toml")};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
  ASSERT_TRUE(reader.ok());
  Result<io::ClipRecord> clip = reader->read_clip("cmu_14_14_jumpingjacks_30fps_adcmu");
  ASSERT_TRUE(clip.ok()) << clip.status().to_string();
  Result<Skeleton> target = reader->read_skeleton(clip->skeleton);
  ASSERT_TRUE(target.ok());
  Result<io::BvhData> walk = io::read_bvh(data_path("bvh/cmu_12_01_walk_cgspeed.bvh"));
  ASSERT_TRUE(walk.ok());
  EXPECT_EQ(target->num_joints(), walk->skeleton.num_joints()) << "the target is the walk's hierarchy";
  EXPECT_LT(metric(*clip, "max_bone_length_error"), 1e-6 * skeleton_height(*target));
  // And the archive's positions keep every bone at the target's length (float32 positions).
  double worst = 0;
  const int J = target->num_joints();
  for (long long f = 0; f < clip->motion.num_frames(); ++f)
    for (JointIndex j = 1; j < J; ++j) {
      const double len = (clip->positions[static_cast<size_t>(f * J + j)] -
                          clip->positions[static_cast<size_t>(f * J + target->parent(j))])
                             .norm();
      worst = std::max(worst, std::abs(len - target->offset(j).norm()));
    }
  EXPECT_LT(worst, 1e-4 * skeleton_height(*target));
}

// Runs `args` (a command that writes the archive `out`) and reads clip `name` back with its
// skeleton. A failure on the way is a test failure, and nullopt.
struct ArchivedClip {
  io::ClipRecord clip;
  Skeleton skeleton;
};
std::optional<ArchivedClip> run_and_read_clip(const std::vector<std::string>& args, const std::string& out,
                                              const std::string& name) {
  const CliResult r = run_cli(args);
  if (r.exit_code != 0) {
    ADD_FAILURE() << describe(args, r);
    return std::nullopt;
  }
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
  Result<io::ClipRecord> clip = reader.ok() ? reader->read_clip(name) : Result<io::ClipRecord>(reader.status());
  Result<Skeleton> skeleton = clip.ok() ? reader->read_skeleton(clip->skeleton) : Result<Skeleton>(clip.status());
  if (!skeleton.ok()) {
    ADD_FAILURE() << out << ": " << skeleton.status().to_string();
    return std::nullopt;
  }
  return ArchivedClip{std::move(clip).value(), std::move(skeleton).value()};
}

// A job config asking for automatic foot contacts, in `dir`.
std::string feet_config(const TempDir& dir) {
  const std::string path = dir / "feet.toml";
  std::ofstream(path) << "[contacts]\nfeet = true\n";
  return path;
}

// sst20's moving "root" (on its hips) and Unreal's static "root" (on the floor) share the
// presets' "Root" key. Paired, the mannequin's root followed the hips and its pelvis stood
// a pelvis height above them: the body walked 95 cm up in the air. Unpaired, the root
// stays on the floor, the pelvis carries the body and the feet touch the floor.
TEST(CliRetarget, AStaticFloorRootDoesNotFollowAMovingHipRoot) {
  TempDir dir;
  const std::string out = dir / "sst20_ue.h5";
  const std::optional<ArchivedClip> got = run_and_read_clip(
      {"retarget", data_path("bvh/sst20_walk_circle_padded_names.bvh"), "-o", out, "--target-skeleton",
       data_path("skeletons/ue_mannequin_layout.toml")},
      out, "sst20_walk_circle_padded_names");
  ASSERT_TRUE(got.has_value());
  const io::ClipRecord* clip = &got->clip;
  ASSERT_EQ(got->skeleton.joint_name(0), "root");
  const int J = got->skeleton.num_joints();
  std::vector<double> lowest;
  long long root_moved = 0;
  for (long long f = 0; f < clip->motion.num_frames(); ++f) {
    root_moved += clip->positions[static_cast<size_t>(f * J)].norm() > 1e-6 ? 1 : 0;
    double low = INFINITY;
    for (int j = 0; j < J; ++j) low = std::min(low, double(clip->positions[static_cast<size_t>(f * J + j)].z()));
    lowest.push_back(low);
  }
  EXPECT_EQ(root_moved, 0) << "frames whose root left the origin";
  std::nth_element(lowest.begin(), lowest.begin() + static_cast<long>(lowest.size() / 2), lowest.end());
  EXPECT_LT(std::abs(lowest[lowest.size() / 2]), 2.0) << "centimetres: the median frame's lowest joint";
}

// Foot contacts onto a target whose rest pose lies along +X (LAFAN1's layout): the joints'
// clearances come from the target standing (its retarget pose), not from the rest heights,
// where ankles and toes lie level with the hips. From the rest the toes were held 6 cm
// above the floor against their ankles' plants: the CMU walk's floor residual was 0.25 and
// its jitter_ratio 2.4, the running clip's 1.6 and 24 (onto Mixamo's standing layout: 1.8).
TEST(CliRetarget, FootContactsOnALyingRestTargetUseItsStandingHeights) {
  TempDir dir;
  const std::string config = feet_config(dir);
  for (const auto& [clip_name, jitter] : {std::pair<std::string, double>{"cmu_12_01_walk_cgspeed", 1.5},
                                          {"meta27_running", 2.5}}) {
    const std::string out = dir / (clip_name + ".h5");
    const std::optional<ArchivedClip> got =
        run_and_read_clip({"retarget", data_path("bvh/" + clip_name + ".bvh"), "-o", out, "--target-skeleton",
                           data_path("skeletons/lafan1_layout.toml"), "--config", config},
                          out, clip_name);
    ASSERT_TRUE(got.has_value()) << clip_name;
    const io::ClipRecord* clip = &got->clip;
    EXPECT_GT(metric(*clip, "constrained_frames"), 100) << clip_name;
    EXPECT_LE(metric(*clip, "jitter_ratio"), jitter) << clip_name;
    // 0.2% of the body's 175 cm (the running toes, soft mode, 0.26: the layout's toes have
    // no end site, so a toe pitched below its standing height meets the floor at once).
    EXPECT_LE(metric(*clip, "max_floor_penetration"), 0.35) << clip_name << " (centimetres)";
  }
}

// Feet contacts of the CMU walk on the Unreal and Xsens layouts, whose ankles sit 8-10 cm
// over their lowest rest point: the ankles' floors used to hold them at that clearance on
// every frame, 0.50 / 0.55 cm above where the heel strikes put them, against their plants
// (jitter_ratio 2.98 / 3.33). They now dip as the reference's ankles do.
TEST(CliRetarget, FootContactsLetTheAnkleDipAtHeelStrike) {
  TempDir dir;
  const std::string config = feet_config(dir);
  for (const std::string layout : {"ue_mannequin_layout", "xsens_mvn_layout"}) {
    const std::string out = dir / (layout + ".h5");
    const std::optional<ArchivedClip> got =
        run_and_read_clip({"retarget", data_path("bvh/cmu_12_01_walk_cgspeed.bvh"), "-o", out, "--target-skeleton",
                           data_path("skeletons/" + layout + ".toml"), "--config", config},
                          out, "cmu_12_01_walk_cgspeed");
    ASSERT_TRUE(got.has_value()) << layout;
    const io::ClipRecord* clip = &got->clip;
    EXPECT_LE(metric(*clip, "max_floor_penetration"), 0.1) << layout << " (centimetres)";
    EXPECT_LE(metric(*clip, "jitter_ratio"), 2.6) << layout;
  }
}

// The largest second difference of the `knees`' positions, centred on frame `first` on, for a
// retarget of tests/data/bvh/CLIP.bvh onto skeletons/TARGET.toml with `extra` arguments
// (INFINITY if the run fails).
double largest_knee_jerk(const TempDir& dir, const std::string& clip, const std::string& target,
                         const std::vector<std::string>& knees, long long first,
                         const std::vector<std::string>& extra, const std::string& name) {
  const std::string out = dir / (name + ".h5");
  std::vector<std::string> args = {"retarget", data_path("bvh/" + clip + ".bvh"), "-o", out,
                                   "--target-skeleton", data_path("skeletons/" + target + ".toml")};
  args.insert(args.end(), extra.begin(), extra.end());
  const std::optional<ArchivedClip> got = run_and_read_clip(args, out, clip);
  EXPECT_TRUE(got.has_value()) << name;
  if (!got) return INFINITY;
  const int J = got->skeleton.num_joints();
  double worst = 0;
  for (const std::string& knee : knees) {
    const auto k = static_cast<size_t>(*got->skeleton.find(knee));
    const auto at = [&](long long f) { return got->clip.positions[static_cast<size_t>(f * J) + k]; };
    for (long long f = std::max(1LL, first); f + 1 < got->clip.motion.num_frames(); ++f)
      worst = std::max(worst, (at(f + 1) - 2 * at(f) + at(f - 1)).norm());
  }
  return worst;
}

// The CMU walk onto the Unreal layout with foot contacts: at mid-stance the floor lifts
// the planted foot about 2 cm while the transfer's leg is straight, so the knee must bend,
// and a straight leg has no side to bend to. The stance knee swung 10-15 cm across from
// one frame to the next (frames 242 and 256; its largest second difference 14.4 cm
// against the transfer's 3.9). It now bends towards the toes (limb_start.h, 2b) and moves
// as smoothly as in the transfer.
TEST(CliRetarget, FootContactsBendAStraightStanceKneeWithoutJumps) {
  TempDir dir;
  const std::string config = feet_config(dir);
  // Second differences centred on frame 2 and later (they read frame 1 on): the file's
  // frame 0 is a T-pose.
  const auto jerk = [&](const std::vector<std::string>& extra, const std::string& name) {
    return largest_knee_jerk(dir, "cmu_12_01_walk_cgspeed", "ue_mannequin_layout", {"calf_l", "calf_r"}, 2, extra,
                             name);
  };
  const double transfer = jerk({}, "transfer");
  const double contacts = jerk({"--config", config}, "contacts");
  std::cout << "largest knee second difference (cm): transfer " << transfer << ", with contacts " << contacts << "\n";
  EXPECT_LT(contacts, 1.2 * transfer);
}

// A ramp into a toe plant whose anchor is beyond the leg while the hip travels on: meta27's
// walk onto the Mixamo layout. With the reach eased over 0.2% of the leg on the ramps, as on
// the spans, the stance knee snapped to 179 degrees and bent back to 149 within 12 frames
// (largest knee second difference 15.2x the transfer's); eased over up to 1.2% half-way
// through a ramp, it peaks at 172 (9.3x; the rest is the planted foot's own geometry).
TEST(CliRetarget, AFootRampingIntoAnOutOfReachPlantDoesNotSnapItsKneeStraight) {
  TempDir dir;
  const std::string config = feet_config(dir);
  const auto jerk = [&](const std::vector<std::string>& extra, const std::string& name) {
    return largest_knee_jerk(dir, "meta27_walk_clap", "mixamo_layout", {"mixamorig:LeftLeg", "mixamorig:RightLeg"}, 1,
                             extra, name);
  };
  const double transfer = jerk({}, "transfer");
  const double contacts = jerk({"--config", config}, "contacts");
  std::cout << "largest knee second difference: transfer " << transfer << ", with contacts " << contacts << " ("
            << contacts / transfer << "x)\n";
  EXPECT_LT(contacts, 11.0 * transfer);
}

// The same two files without rigs: each side's names are recognised as a shipped preset's
// (cmu_adcmu, cmu), so the run pairs the bodies as the explicit rigs do, to the bit, and
// says so. Joint names alone would pair the adcmu "LeftShoulder" (an upper arm) with the
// cgspeed "LeftShoulder" (a clavicle).
TEST(CliRetarget, WithoutRigsTheShippedPresetsAreInferredFromJointNames) {
  TempDir dir;
  const std::string jj = data_path("bvh/cmu_14_14_jumpingjacks_30fps_adcmu.bvh");
  const std::string walk = data_path("bvh/cmu_12_01_walk_cgspeed.bvh");
  const std::vector<std::string> given = {"retarget", jj, "-o", dir / "given.h5", "--target-bvh", walk,
                                          "--source-rig", source_path("configs/rigs/cmu_adcmu.toml"),
                                          "--target-rig-map", source_path("configs/rigs/cmu.toml")};
  const std::vector<std::string> inferred = {"retarget", jj, "-o", dir / "inferred.h5", "--target-bvh", walk};
  const CliResult g = run_cli(given), i = run_cli(inferred);
  ASSERT_EQ(g.exit_code, 0) << describe(given, g);
  ASSERT_EQ(i.exit_code, 0) << describe(inferred, i);
  EXPECT_NE(i.err.find("note: joints paired through rig presets (reference: inferred cmu_adcmu (31 of 31 "
                       "entries); target: inferred cmu"),
            std::string::npos)
      << i.err;
  EXPECT_EQ(g.err.find("note:"), std::string::npos) << "explicit rigs need no note: " << g.err;
  Result<io::ArchiveReader> a = io::ArchiveReader::open(dir / "given.h5");
  Result<io::ArchiveReader> b = io::ArchiveReader::open(dir / "inferred.h5");
  ASSERT_TRUE(a.ok() && b.ok());
  Result<io::ClipRecord> ca = a->read_clip("cmu_14_14_jumpingjacks_30fps_adcmu");
  Result<io::ClipRecord> cb = b->read_clip("cmu_14_14_jumpingjacks_30fps_adcmu");
  ASSERT_TRUE(ca.ok() && cb.ok());
  EXPECT_EQ(clip_difference(*ca, *cb), "");
  EXPECT_LT(metric(*cb, "mean_direction_error_deg"), 1e-6);
}

// A file whose joints carry the canonical names themselves pairs with a body of a known
// rig (the Mixamo layout) as if that rig had been given: the same archive, to the bit.
TEST(CliRetarget, CanonicalNamesPairWithAnInferredPresetsKeys) {
  TempDir dir;
  const Skeleton humanoid = make_humanoid();
  const std::string source = dir / "canonical.bvh";
  ASSERT_TRUE(io::write_bvh(source, humanoid, make_humanoid_motion(humanoid, 7, 40), {}).ok());
  const std::string mixamo = data_path("skeletons/mixamo_layout.toml");
  const std::vector<std::string> given = {"retarget", source, "-o", dir / "given.h5", "--target-skeleton", mixamo,
                                          "--target-rig-map", source_path("configs/rigs/mixamo.toml")};
  const std::vector<std::string> inferred = {"retarget", source, "-o", dir / "inferred.h5", "--target-skeleton",
                                             mixamo};
  const CliResult g = run_cli(given), i = run_cli(inferred);
  ASSERT_EQ(g.exit_code, 0) << describe(given, g);
  ASSERT_EQ(i.exit_code, 0) << describe(inferred, i);
  EXPECT_NE(i.err.find("; target: inferred mixamo ("), std::string::npos) << i.err;
  Result<io::ArchiveReader> a = io::ArchiveReader::open(dir / "given.h5");
  Result<io::ArchiveReader> b = io::ArchiveReader::open(dir / "inferred.h5");
  ASSERT_TRUE(a.ok() && b.ok());
  Result<io::ClipRecord> ca = a->read_clip("canonical");
  Result<io::ClipRecord> cb = b->read_clip("canonical");
  ASSERT_TRUE(ca.ok() && cb.ok()) << ca.status().to_string() << cb.status().to_string();
  EXPECT_EQ(clip_difference(*ca, *cb), "");
}

// The canonical humanoid with every joint renamed by `rename` (the root's empty parent kept).
Skeleton renamed_humanoid(const std::function<std::string(const std::string&)>& rename) {
  SkeletonDesc d = humanoid_desc();
  for (JointDesc& j : d.joints) {
    j.name = rename(j.name);
    if (!j.parent.empty()) j.parent = rename(j.parent);
  }
  return build_or_die(d);
}

// Limb names that say nothing (no side, no part: "j7"): the run completes, as the spine and
// head do pair, but warns that most of the target follows nothing.
TEST(CliRetarget, AMappingThatLeavesTheLimbsUnmappedIsAWarning) {
  TempDir dir;
  const auto opaque = [](const std::string& name) {
    return "j" + std::to_string(std::hash<std::string>{}(name) % 100000);
  };
  const Skeleton body = renamed_humanoid([&](const std::string& name) {
    for (const char* keep : {"Hips", "Spine", "Chest", "Neck", "Head"})
      if (name == keep) return name;
    return opaque(name);
  });
  const std::string source = dir / "studio.bvh";
  ASSERT_TRUE(io::write_bvh(source, body, make_humanoid_motion(body, 3, 10), {}).ok());
  const std::vector<std::string> args = {"retarget", source, "-o", dir / "out.h5", "--target-skeleton",
                                         data_path("skeletons/mixamo_layout.toml")};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_NE(r.err.find("warning: most of the target follows no reference joint (5 of 65 mapped"), std::string::npos)
      << r.err;
  // Only the legs unnamed (an upper-body capture's rig, say): the arms pair, the legs warn.
  const Skeleton legless = renamed_humanoid([&](const std::string& name) {
    const bool leg = name.find("Leg") != std::string::npos || name.find("Foot") != std::string::npos ||
                     name.find("Toes") != std::string::npos;
    return leg ? opaque(name) : name;
  });
  const std::string upper = dir / "upper.bvh";
  ASSERT_TRUE(io::write_bvh(upper, legless, make_humanoid_motion(legless, 3, 10), {}).ok());
  const std::vector<std::string> upper_args = {"retarget", upper, "-o", dir / "upper.h5", "--target-skeleton",
                                               data_path("skeletons/mixamo_layout.toml")};
  const CliResult u = run_cli(upper_args);
  ASSERT_EQ(u.exit_code, 0) << describe(upper_args, u);
  EXPECT_NE(u.err.find("warning: the target's leg from \"mixamorig:"), std::string::npos) << u.err;
  // A well-mapped pair says nothing of the kind.
  const std::vector<std::string> good = {"retarget", data_path("bvh/cmu_12_01_walk_cgspeed.bvh"), "-o",
                                         dir / "good.h5", "--target-skeleton", data_path("skeletons/mixamo_layout.toml")};
  const CliResult g = run_cli(good);
  ASSERT_EQ(g.exit_code, 0) << describe(good, g);
  EXPECT_EQ(g.err.find("warning:"), std::string::npos) << g.err;
}

// Names of no shipped preset (3ds Max Biped's) are named from the hierarchy: the clip pairs
// with the Mixamo layout as the canonical humanoid does, bit for bit, and the note says so.
TEST(CliRetarget, AnUnknownRigsJointsAreNamedFromTheHierarchy) {
  TempDir dir;
  const Skeleton canonical = make_humanoid();
  const Skeleton biped = renamed_humanoid([](const std::string& name) {
    static const std::map<std::string, std::string> parts = {
        {"Hips", "Pelvis"},   {"Spine", "Spine"},   {"Chest", "Spine1"},     {"Neck", "Neck"},
        {"Head", "Head"},     {"Shoulder", "Clavicle"}, {"UpperArm", "UpperArm"}, {"LowerArm", "Forearm"},
        {"Hand", "Hand"},     {"UpperLeg", "Thigh"}, {"LowerLeg", "Calf"},   {"Foot", "Foot"},
        {"Toes", "Toe0"}};
    for (const char* side : {"Left", "Right"})
      if (name.rfind(side, 0) == 0)
        return std::string("Bip01 ") + side[0] + " " + parts.at(name.substr(std::string(side).size()));
    return "Bip01 " + parts.at(name);
  });
  const Motion motion = make_humanoid_motion(canonical, 5, 30);
  const std::string mixamo = data_path("skeletons/mixamo_layout.toml");
  for (const auto& [name, body] : {std::pair<std::string, const Skeleton*>{"canonical", &canonical}, {"biped", &biped}}) {
    ASSERT_TRUE(io::write_bvh(dir / (name + ".bvh"), *body, motion, {}).ok());
    const std::vector<std::string> args = {"retarget", dir / (name + ".bvh"), "-o", dir / (name + ".h5"),
                                           "--target-skeleton", mixamo};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    EXPECT_EQ(r.err.find("warning:"), std::string::npos) << r.err;
    if (name == "biped") {
      EXPECT_NE(r.err.find("reference: inferred humanoid (21 joints named from the hierarchy"), std::string::npos)
          << r.err;
    }
  }
  Result<io::ArchiveReader> a = io::ArchiveReader::open(dir / "canonical.h5");
  Result<io::ArchiveReader> b = io::ArchiveReader::open(dir / "biped.h5");
  ASSERT_TRUE(a.ok() && b.ok());
  Result<io::ClipRecord> ca = a->read_clip("canonical");
  Result<io::ClipRecord> cb = b->read_clip("biped");
  ASSERT_TRUE(ca.ok() && cb.ok()) << ca.status().to_string() << cb.status().to_string();
  EXPECT_EQ(clip_difference(*ca, *cb), "");
}

// Scale groups need canonical names: a file of a known rig has them without a rig file.
TEST(CliRetarget, ScaleGroupsWorkOnAKnownRigWithoutARigFile) {
  TempDir dir;
  const std::string jj = data_path("bvh/cmu_14_14_jumpingjacks_30fps_adcmu.bvh");
  const std::vector<std::string> args = {"retarget", jj, "-o", dir / "legs.h5", "--scale", "legs=1.25"};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_NE(r.err.find("scale groups resolved through rig preset inferred from joint names: cmu_adcmu"),
            std::string::npos)
      << r.err;
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(dir / "legs.h5");
  ASSERT_TRUE(reader.ok());
  Result<io::ClipRecord> clip = reader->read_clip("cmu_14_14_jumpingjacks_30fps_adcmu");
  ASSERT_TRUE(clip.ok());
  Result<Skeleton> target = reader->read_skeleton(clip->skeleton);
  Result<io::BvhData> source = io::read_bvh(jj);
  ASSERT_TRUE(target.ok() && source.ok());
  // The knees' and ankles' offsets (the thigh and shin bones) grow by 1.25; the arms do not.
  for (const char* joint : {"LeftKnee", "LeftAnkle", "RightKnee", "RightAnkle", "LeftElbow"}) {
    const JointIndex t = *target->find(joint), s = *source->skeleton.find(joint);
    const double factor = std::string(joint) == "LeftElbow" ? 1.0 : 1.25;
    EXPECT_NEAR(target->offset(t).norm(), factor * source->skeleton.offset(s).norm(), 1e-5) << joint;
  }
}

// Clips that cannot make an archive entry fail (exit 1, recorded under /failures), never
// "complete" with garbage: a BVH without frames, and a target so large (x1e38) that its
// positions leave float32's range (they would have been stored as inf with exit 0).
TEST(CliRetarget, ClipsTheArchiveCannotHoldAreFailuresWithTheirReason) {
  TempDir dir;
  const std::string head =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
      "Yrotation\n JOINT Chest\n {\n  OFFSET 0 5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\n";
  const std::string empty = dir / "empty.bvh", one = dir / "one.bvh";
  std::ofstream(empty) << head << "Frames: 0\nFrame Time: 0.04\n";
  std::ofstream(one) << head << "Frames: 1\nFrame Time: 0.04\n0 1 0 0 0 0 0 0 0\n";
  struct Case {
    std::string file, scale, message;
  };
  for (const Case& c : {Case{empty, "default=1.2", empty + ": error: no frames (\"Frames: 0\"): nothing to retarget"},
                        Case{one, "default=1e38", "/clips/one/positions: error: frame 0: a value is beyond float32's range"}}) {
    const std::string out = dir / "out.h5";
    const std::vector<std::string> args = {"retarget", c.file, "-o", out, "--scale", c.scale, "--overwrite"};
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << describe(args, r);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << describe(args, r);
    EXPECT_NE(r.err.find("0 complete, 1 failed"), std::string::npos) << r.err;
    Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
    ASSERT_TRUE(reader.ok()) << reader.status().to_string();
    EXPECT_TRUE(reader->clip_names().empty());
    EXPECT_EQ(reader->failures().size(), 1u);
  }
}

// Joint positions (.npy and .csv) with a topology file: Algorithm 1 then the transfer.
TEST(CliRetarget, PositionsFilesWithSourceSkeleton) {
  TempDir dir;
  for (const char* ext : {"npy", "csv"}) {
    SCOPED_TRACE(ext);
    const std::string out = dir / (std::string("chain5_") + ext + ".h5");
    const std::vector<std::string> args = {"retarget", data_path(std::string("positions/chain5.") + ext),
                                           "-o", out, "--source-skeleton",
                                           data_path("positions/chain5_skeleton.toml"), "--scale", "default=2",
                                           "--root-translation", "copy"};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
    ASSERT_TRUE(reader.ok());
    Result<io::ClipRecord> clip = reader->read_clip("chain5");
    ASSERT_TRUE(clip.ok()) << clip.status().to_string();
    ASSERT_EQ(clip->motion.num_frames(), 4);
    ASSERT_EQ(clip->motion.num_joints, 5);
    Result<Skeleton> target = reader->read_skeleton(clip->skeleton);
    ASSERT_TRUE(target.ok());
    // Offsets 1, 1, 1, 0.5 scaled by 2.
    EXPECT_NEAR(target->offset(1).norm(), 2.0, 1e-6);
    EXPECT_NEAR(target->offset(4).norm(), 1.0, 1e-6);
    EXPECT_LT(metric(*clip, "max_bone_length_error"), 1e-5);
    // Root copied: moves +0.1 along x per frame.
    for (long long f = 1; f < 4; ++f)
      EXPECT_NEAR(clip->motion.root_translations[static_cast<size_t>(f)].x() -
                      clip->motion.root_translations[static_cast<size_t>(f - 1)].x(),
                  0.1, 1e-6);
  }
  // Without a topology the positions cannot be read: exit 2 and a message naming the need.
  const std::vector<std::string> bad = {"retarget", data_path("positions/chain5.npy"), "-o", dir / "x.h5",
                                        "--scale", "default=2"};
  const CliResult r = run_cli(bad);
  EXPECT_EQ(r.exit_code, 2) << describe(bad, r);
  EXPECT_NE(r.err.find("skeleton"), std::string::npos) << r.err;
}

// A BVH exported Y down (its rest pose and its poses upside down) stands up on the target
// like the original when told (--source-up -y); the guess keeps only the axis.
TEST(CliRetarget, AYDownBvhStandsUpWithSourceUp) {
  TempDir dir;
  Result<io::BvhData> walk = io::read_bvh(data_path("bvh/cmu_12_01_walk_cgspeed.bvh"));
  ASSERT_TRUE(walk.ok()) << walk.status().to_string();
  const Quat turn = half_turn_after(Axis::kY);
  Result<Skeleton> upside_down = turn_skeleton(walk->skeleton, turn);
  ASSERT_TRUE(upside_down.ok());
  Motion motion = walk->motion;
  turn_motion(motion, turn);
  const std::string down_bvh = dir / "walk_down.bvh";
  ASSERT_TRUE(io::write_bvh(down_bvh, *upside_down, motion, walk->channels).ok());

  const std::string target_path = data_path("skeletons/mixamo_layout.toml");
  Result<Skeleton> target = io::load_skeleton(target_path);
  ASSERT_TRUE(target.ok());
  const double height = skeleton_height(*target);
  const std::optional<JointIndex> hips = target->find("mixamorig:Hips"), head = target->find("mixamorig:Head");
  ASSERT_TRUE(hips && head);
  const auto retarget = [&](const std::string& input, const std::string& name,
                            std::vector<std::string> extra) -> std::optional<io::ClipRecord> {
    const std::string out = dir / (name + ".h5");
    std::vector<std::string> args = {"retarget", input, "-o", out, "--target-skeleton", target_path};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << describe(args, r);
    Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
    if (!reader.ok()) return std::nullopt;
    Result<io::ClipRecord> clip = reader->read_clip(std::filesystem::path(input).stem().string());
    if (!clip.ok()) return std::nullopt;
    return std::move(*clip);
  };
  const std::optional<io::ClipRecord> original = retarget(data_path("bvh/cmu_12_01_walk_cgspeed.bvh"), "original", {});
  const std::optional<io::ClipRecord> stood = retarget(down_bvh, "stood", {"--source-up", "-y"});
  const std::optional<io::ClipRecord> guessed = retarget(down_bvh, "guessed", {});
  ASSERT_TRUE(original && stood && guessed);
  const long long frames = walk->motion.num_frames();
  const auto at = [&](const io::ClipRecord& c, long long f, JointIndex j) {
    return c.positions[static_cast<size_t>(f * target->num_joints() + j)];
  };
  long long head_down = 0;
  for (long long f = 0; f < frames; ++f) {
    EXPECT_NEAR(at(*stood, f, *hips).y(), at(*original, f, *hips).y(), 1e-4 * height) << "frame " << f;
    EXPECT_NEAR(at(*stood, f, *head).y(), at(*original, f, *head).y(), 1e-4 * height) << "frame " << f;
    if (at(*guessed, f, *head).y() < at(*guessed, f, *hips).y()) ++head_down;
  }
  EXPECT_EQ(head_down, frames);  // not told, the file stays as it was written, with a warning
  const CliResult warned = run_cli({"retarget", down_bvh, "-o", dir / "warned.h5", "--target-skeleton", target_path});
  EXPECT_NE(warned.err.find("warning: the legs point up the +y axis in the rest pose and the motion"),
            std::string::npos)
      << warned.err;
  EXPECT_NE(warned.err.find("--source-up -y"), std::string::npos) << warned.err;
  EXPECT_NEAR(metric(*stood, "mean_direction_error_deg"), metric(*original, "mean_direction_error_deg"), 1e-4);
}

TEST(CliRetarget, ExistingOutputIsNotClobbered) {
  TempDir dir;
  const std::string out = dir / "o.h5";
  const std::vector<std::string> args = {"retarget", data_path("bvh/edge_pybvh_test1_xzy_mixed_orders.bvh"), "-o",
                                         out, "--scale", "default=1.1"};
  ASSERT_EQ(run_cli(args).exit_code, 0);
  const auto before = fs::last_write_time(out);
  const CliResult again = run_cli(args);
  EXPECT_EQ(again.exit_code, 2) << describe(args, again);
  EXPECT_NE(again.err.find(out), std::string::npos) << again.err;
  EXPECT_EQ(fs::last_write_time(out), before);
  std::vector<std::string> over = args;
  over.push_back("--overwrite");
  EXPECT_EQ(run_cli(over).exit_code, 0);
}

TEST(CliDemo, RunsFromAnotherWorkingDirectory) {
  TempDir dir;
  CliOptions opts;
  opts.cwd = dir.path();
  const std::string out = dir / "demo.h5";
  const std::vector<std::string> args = {"demo", "-o", out};
  const CliResult r = run_cli(args, opts);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  EXPECT_EQ(complete_clips(*reader).size(), 3u);
  EXPECT_NE(r.out.find("clips (3)"), std::string::npos) << r.out;
  // Nothing was written into the working directory.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  // Without -o: a temporary archive, still exit 0.
  const CliResult plain = run_cli({"demo"}, opts);
  EXPECT_EQ(plain.exit_code, 0) << describe({"demo"}, plain);
}

// Off a terminal: no progress line; stderr holds only the one summary line (these files
// give no warnings); --quiet prints no summary either.
TEST(CliProgress, OffATerminalOnlyTheSummaryAndQuietNothing) {
  TempDir dir;
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({data_path("bvh/edge_pybvh_test1_xzy_mixed_orders.bvh"),
                            data_path("bvh/edge_pybvh_test2_crlf_yxz_space_indent.bvh")},
                           "o.h5", "[target.scale]\ndefault = 1.1\n"));
  const std::vector<std::string> args = {"run", job};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << "a progress line was drawn off a terminal";
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("2 clips: 2 complete, 0 failed"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  const std::vector<std::string> quiet = {"run", job, "--quiet", "--overwrite"};
  const CliResult q = run_cli(quiet);
  ASSERT_EQ(q.exit_code, 0) << describe(quiet, q);
  EXPECT_TRUE(q.err.empty()) << q.err;
  EXPECT_TRUE(q.out.empty()) << q.out;

  // Warnings still come through --quiet (the MALFORMED fixture declares one frame too few).
  const std::string warn_job = dir / "warn.toml";
  write_text(warn_job, job_toml({data_path("bvh/MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh")}, "w.h5",
                                "[target.scale]\ndefault = 1.1\n"));
  const CliResult w = run_cli({"run", warn_job, "--quiet"});
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_NE(w.err.find("MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh:"), std::string::npos) << w.err;
  EXPECT_EQ(w.err.find("motionmill: 1 clips"), std::string::npos) << w.err;
}

// The JSON report: per clip frames, per-stage seconds, metrics and status; totals.
TEST(CliReport, HasPerClipStagesAndTotals) {
  TempDir dir;
  const std::string job = dir / "job.toml";
  write_text(job, job_toml({data_path("bvh/cmu_12_01_walk_cgspeed.bvh")}, "o.h5",
                           "[target.scale]\ndefault = 1.1\n[contacts]\nfeet = true\n"));
  const std::string report = dir / "r.json";
  const std::vector<std::string> args = {"run", job, "--report", report, "--threads", "2"};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  const std::string text = read_text(report);
  for (const char* key : {"\"clips\"", "\"name\":\"cmu_12_01_walk_cgspeed\"", "\"status\":\"complete\"",
                          "\"frames\"", "\"seconds\"", "\"read\"", "\"reference_fk\"", "\"transfer\"", "\"target_fk\"",
                          "\"solve\"", "\"metrics\"", "\"write\"", "\"max_bone_length_error\"", "\"totals\"",
                          "\"frames_per_second\"", "\"clips_per_second\"", "\"peak_rss_bytes\"", "\"threads\":2",
                          "\"stage_seconds\"", "\"failures\""})
    EXPECT_NE(text.find(key), std::string::npos) << key << " missing in\n" << text;
  Result<io::BvhData> bvh = io::read_bvh(data_path("bvh/cmu_12_01_walk_cgspeed.bvh"));
  ASSERT_TRUE(bvh.ok());
  EXPECT_NE(text.find("\"frames\":" + std::to_string(bvh->motion.num_frames())), std::string::npos) << text;
}

}  // namespace
}  // namespace motionmill::test
