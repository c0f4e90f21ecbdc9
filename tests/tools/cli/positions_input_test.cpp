// Joint-position input end to end: shipped topologies, the clip's up axis and unit, column
// orders (a topology listed in its dataset's order, a CSV header in any order).

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <optional>

#include "engine/kinematics/fk.h"
#include "engine/skeleton/measure.h"
#include "io/config/skeleton_file.h"
#include "io/hdf5/archive_reader.h"
#include "tests/engine/retarget/humanoid_fixture.h"
#include "tests/tools/cli/archive_compare.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {
namespace {

// Writes frame-major positions as CSV, file column c holding joint columns[c] of `poses`
// (joint c when `columns` is empty); `header` names the columns ("Name_x,Name_y,Name_z,...")
// when non-empty.
void write_positions_csv(const std::string& path, const Poses& poses, long long frames, int joints,
                         const std::vector<size_t>& columns = {}, const std::vector<std::string>& header = {}) {
  std::ofstream out(path);
  out.precision(17);
  for (size_t c = 0; c < header.size(); ++c)
    out << (c ? "," : "") << header[c] << "_x," << header[c] << "_y," << header[c] << "_z";
  if (!header.empty()) out << "\n";
  for (long long f = 0; f < frames; ++f) {
    for (size_t c = 0; c < static_cast<size_t>(joints); ++c) {
      const Vec3& x = poses.position(f, static_cast<JointIndex>(columns.empty() ? c : columns[c]));
      out << (c ? "," : "") << x.x() << "," << x.y() << "," << x.z();
    }
    out << "\n";
  }
}

// Random milder poses (30% of make_humanoid_motion's) whose first frame, the neutral, is
// the T-pose.
Motion mild_motion(const Skeleton& body, std::uint64_t seed, long long frames) {
  Motion motion = make_humanoid_motion(body, seed, frames);
  for (Quat& q : motion.local_rotations) q = Quat::Identity().slerp(0.3, q);
  for (JointIndex j = 0; j < body.num_joints(); ++j) motion.rotation(0, j) = Quat::Identity();
  return motion;
}

// The one clip `name` of an archive (nullopt, with a test failure, when it cannot be read).
std::optional<io::ClipRecord> read_only_clip(const std::string& archive, const std::string& name) {
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(archive);
  if (!reader.ok()) {
    ADD_FAILURE() << reader.status().to_string();
    return std::nullopt;
  }
  Result<io::ClipRecord> clip = reader->read_clip(name);
  if (!clip.ok()) {
    ADD_FAILURE() << clip.status().to_string();
    return std::nullopt;
  }
  return std::move(*clip);
}

// SMPL joint positions (the shipped smpl24 topology, columns in SMPL's order) onto the
// Mixamo layout with no rig file: the names pair through the hierarchy naming, the clip
// completes without warnings, and the recovered bones stay rigid.
TEST(CliPositions, SmplRetargetThroughTheShippedTopology) {
  TempDir dir;
  const std::string topology = source_path("configs/skeletons/smpl24.toml");
  Result<Skeleton> smpl = io::load_skeleton(topology);
  ASSERT_TRUE(smpl.ok()) << smpl.status().to_string();
  const Motion motion = mild_motion(*smpl, 11, 12);
  const std::string csv = dir / "smpl_clip.csv";
  write_positions_csv(csv, compute_poses(*smpl, motion), motion.num_frames(), smpl->num_joints());
  const std::string out = dir / "smpl.h5";
  const std::vector<std::string> args = {"retarget", csv, "-o", out, "--source-skeleton", topology,
                                         "--target-skeleton", data_path("skeletons/mixamo_layout.toml"),
                                         "--source-fps", "50"};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  EXPECT_EQ(r.err.find("warning:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("reference: inferred humanoid (22 joints named from the hierarchy"), std::string::npos) << r.err;
  const std::optional<io::ClipRecord> clip = read_only_clip(out, "smpl_clip");
  ASSERT_TRUE(clip);
  EXPECT_EQ(clip->motion.fps, 50.0);  // positions files carry none: --source-fps
  EXPECT_EQ(clip->motion.num_frames(), 12);
  EXPECT_LT(metric(*clip, "max_bone_length_error"), 1e-5);
  EXPECT_LT(metric(*clip, "mean_direction_error_deg"), 10.0);
}

// Positions files carry no up axis: Human3.6M and AMASS are Z up (H36M in millimetres), a
// pose estimator's camera frame is Y down, and a clip's first frame (its neutral pose)
// may face any way. The same motion in each lands on the target standing, at the same
// heights.
TEST(CliPositions, StandUpWhateverTheirUpAxisAndUnit) {
  TempDir dir;
  const std::string topology = source_path("configs/skeletons/smpl24.toml");
  Result<Skeleton> smpl = io::load_skeleton(topology);
  ASSERT_TRUE(smpl.ok()) << smpl.status().to_string();
  const Motion motion = mild_motion(*smpl, 7, 10);
  const Poses poses = compute_poses(*smpl, motion);
  struct Variant {
    std::string name;
    std::function<Vec3(const Vec3&)> from_y_up;
  };
  const std::vector<Variant> variants = {
      {"y_up_m", [](const Vec3& p) -> Vec3 { return p; }},
      {"z_up_mm", [](const Vec3& p) -> Vec3 { return Vec3(p.x(), -p.z(), p.y()) * 1000.0; }},
      {"y_down_m", [](const Vec3& p) -> Vec3 { return Vec3(p.x(), -p.y(), -p.z()); }},  // a half turn about X
      {"y_up_facing_x_m", [](const Vec3& p) -> Vec3 { return Vec3(p.z(), p.y(), -p.x()); }},  // a first frame facing +X
  };
  const std::string target_path = data_path("skeletons/mixamo_layout.toml");
  Result<Skeleton> target = io::load_skeleton(target_path);
  ASSERT_TRUE(target.ok());
  const double height = skeleton_height(*target);
  const JointIndex hips = *target->find("mixamorig:Hips"), head = *target->find("mixamorig:Head");
  std::vector<io::ClipRecord> clips;
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    const std::string csv = dir / (v.name + ".csv");
    Poses turned = poses;
    for (Vec3& x : turned.positions) x = v.from_y_up(x);
    write_positions_csv(csv, turned, motion.num_frames(), smpl->num_joints());
    const std::string out = dir / (v.name + ".h5");
    const std::vector<std::string> args = {"retarget", csv, "-o", out, "--source-skeleton", topology,
                                           "--target-skeleton", target_path};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    std::optional<io::ClipRecord> clip = read_only_clip(out, v.name);
    ASSERT_TRUE(clip);
    ASSERT_EQ(clip->positions.size(), static_cast<size_t>(motion.num_frames() * target->num_joints()));
    clips.push_back(std::move(*clip));
  }
  const auto at = [&](const io::ClipRecord& c, long long f, JointIndex j) {
    return c.positions[static_cast<size_t>(f * target->num_joints() + j)];
  };
  for (long long f = 0; f < motion.num_frames(); ++f) {
    for (const io::ClipRecord& c : clips) {
      EXPECT_GT(at(c, f, head).y() - at(c, f, hips).y(), 0.2 * height) << c.name << " frame " << f;  // upright
      EXPECT_NEAR(at(c, f, hips).y(), at(clips[0], f, hips).y(), 1e-4 * height) << c.name << " frame " << f;
      EXPECT_NEAR(at(c, f, head).y(), at(clips[0], f, head).y(), 1e-4 * height) << c.name << " frame " << f;
    }
  }
  for (const io::ClipRecord& c : clips)
    EXPECT_NEAR(metric(c, "mean_direction_error_deg"), metric(clips[0], "mean_direction_error_deg"), 1e-6) << c.name;
  // inspect reads them as a run does.
  const std::vector<std::string> look = {"inspect", dir / "z_up_mm.csv", "--skeleton", topology, "--fps", "50"};
  const CliResult seen = run_cli(look);
  EXPECT_EQ(seen.exit_code, 0) << describe(look, seen);
  EXPECT_NE(seen.out.find("frames: 10 at 50 fps"), std::string::npos) << seen.out;
  EXPECT_NE(seen.out.find("up axis: +z (guessed"), std::string::npos) << seen.out;
  EXPECT_NE(seen.out.find("canonical keys"), std::string::npos) << seen.out;
  const CliResult turned = run_cli({"inspect", dir / "y_down_m.csv", "--skeleton", topology});
  EXPECT_NE(turned.out.find("up axis: +y (guessed"), std::string::npos) << turned.out;
  const CliResult bare = run_cli({"inspect", dir / "z_up_mm.csv"});
  EXPECT_EQ(bare.exit_code, 2);
  EXPECT_NE(bare.err.find("give --skeleton"), std::string::npos) << bare.err;
  // --source-up replaces the guess: the Z-up clip read as Y up lies on its back.
  const std::string lying = dir / "lying.h5";
  const std::vector<std::string> args = {"retarget", dir / "z_up_mm.csv", "-o", lying, "--source-skeleton", topology,
                                         "--target-skeleton", target_path, "--source-up", "y"};
  const CliResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << describe(args, r);
  const std::optional<io::ClipRecord> clip = read_only_clip(lying, "z_up_mm");
  ASSERT_TRUE(clip);
  EXPECT_LT(std::abs(at(*clip, 0, head).y() - at(*clip, 0, hips).y()), 0.1 * height);
}

// Kinect v2's joint order (NTU RGB+D's columns) lists Neck before its parent SpineShoulder:
// the topology is taken in that order, and the clip retargets exactly as the same data in
// parents-first order does.
TEST(CliPositions, AKinectOrderTopologyReadsItsColumnsInThatOrder) {
  TempDir dir;
  const std::string kinect = source_path("configs/skeletons/kinect_v2_25.toml");
  Result<io::PositionsTopology> topology = io::load_positions_topology(kinect);
  ASSERT_TRUE(topology.ok()) << topology.status().to_string();
  ASSERT_EQ(topology->file_order.size(), 25u);  // not parents first
  Result<Skeleton> body = build_skeleton(topology->skeleton);
  ASSERT_TRUE(body.ok());
  const int joints = body->num_joints();
  const Motion motion = mild_motion(*body, 5, 8);
  const Poses poses = compute_poses(*body, motion);

  // The file's column c is the joint the topology file lists c-th.
  std::vector<size_t> file_columns(static_cast<size_t>(joints));
  for (size_t k = 0; k < file_columns.size(); ++k) file_columns[topology->file_order[k]] = k;
  write_positions_csv(dir / "kinect.csv", poses, motion.num_frames(), joints, file_columns);
  // The same data in parents-first order, with that order's topology file.
  write_positions_csv(dir / "ordered.csv", poses, motion.num_frames(), joints);
  ASSERT_TRUE(io::write_skeleton_file(dir / "ordered.toml", *body).ok());

  const std::string target = data_path("skeletons/mixamo_layout.toml");
  const auto run = [&](const std::string& csv, const std::string& topo, const std::string& out) {
    const std::vector<std::string> args = {"retarget", dir / csv, "-o", dir / out, "--source-skeleton", topo,
                                           "--target-skeleton", target};
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << describe(args, r);
    EXPECT_EQ(r.err.find("warning:"), std::string::npos) << r.err;
  };
  run("kinect.csv", kinect, "kinect.h5");
  run("ordered.csv", dir / "ordered.toml", "ordered.h5");
  const std::optional<io::ClipRecord> ca = read_only_clip(dir / "kinect.h5", "kinect");
  const std::optional<io::ClipRecord> cb = read_only_clip(dir / "ordered.h5", "ordered");
  ASSERT_TRUE(ca && cb);
  EXPECT_EQ(clip_difference(*ca, *cb), "");
  EXPECT_LT(metric(*ca, "mean_direction_error_deg"), 10.0);
}

// A CSV header names its columns: they are matched to the topology by name in any order;
// a header naming none of them is ignored with a warning; one naming only some is an error.
TEST(CliPositions, ACsvHeaderMatchesColumnsByName) {
  TempDir dir;
  const std::string topology = source_path("configs/skeletons/h36m17.toml");
  Result<Skeleton> body = io::load_skeleton(topology);
  ASSERT_TRUE(body.ok()) << body.status().to_string();
  const int joints = body->num_joints();
  const Motion motion = mild_motion(*body, 9, 8);
  const Poses poses = compute_poses(*body, motion);
  std::vector<size_t> shuffled(static_cast<size_t>(joints));
  std::vector<std::string> shuffled_names, other_names;
  for (size_t k = 0; k < shuffled.size(); ++k) {
    shuffled[k] = (k * 5 + 3) % shuffled.size();  // 5 and 17 are coprime: a permutation
    shuffled_names.push_back(body->joint_name(static_cast<JointIndex>(shuffled[k])));
    other_names.push_back("p" + std::to_string(k));
  }
  write_positions_csv(dir / "plain.csv", poses, motion.num_frames(), joints);
  write_positions_csv(dir / "named.csv", poses, motion.num_frames(), joints, shuffled, shuffled_names);
  write_positions_csv(dir / "unnamed.csv", poses, motion.num_frames(), joints, {}, other_names);
  std::vector<std::string> partly = shuffled_names;
  partly[4] = "Elsewhere";
  write_positions_csv(dir / "partly.csv", poses, motion.num_frames(), joints, shuffled, partly);

  const std::string target = data_path("skeletons/mixamo_layout.toml");
  const auto run = [&](const std::string& name) {
    const std::vector<std::string> args = {"retarget", dir / (name + ".csv"), "-o", dir / (name + ".h5"),
                                           "--source-skeleton", topology, "--target-skeleton", target};
    return run_cli(args);
  };
  const auto clip = [&](const std::string& name) { return read_only_clip(dir / (name + ".h5"), name); };
  EXPECT_EQ(run("plain").exit_code, 0);
  const CliResult named = run("named");
  EXPECT_EQ(named.exit_code, 0) << named.err;
  EXPECT_EQ(named.err.find("warning:"), std::string::npos) << named.err;
  const CliResult unnamed = run("unnamed");
  EXPECT_EQ(unnamed.exit_code, 0) << unnamed.err;
  EXPECT_NE(unnamed.err.find("warning: the header names none of the topology's joints (first column \"p0\")"),
            std::string::npos)
      << unnamed.err;
  const std::optional<io::ClipRecord> plain = clip("plain"), by_name = clip("named"), positional = clip("unnamed");
  ASSERT_TRUE(plain && by_name && positional);
  EXPECT_EQ(clip_difference(*plain, *by_name), "");
  EXPECT_EQ(clip_difference(*plain, *positional), "");

  const CliResult bad = run("partly");
  EXPECT_EQ(bad.exit_code, 1) << bad.err;
  const std::string missing = body->joint_name(static_cast<JointIndex>(shuffled[4]));
  EXPECT_NE(bad.err.find("joint \"" + missing + "\": the header names 16 of the topology's 17 joints"),
            std::string::npos)
      << bad.err;
}

// A keypoint missing from the first frame, written as (0, 0, 0) as trackers do: that frame
// is not made the neutral pose (a warning names the one that is). A missing hip made the
// neutral would turn the fitted pelvis, and with it the target's, in every frame; here
// every other frame's pelvis is the sound clip's. (Positions may differ by a few percent:
// the leg length that scales the root is measured on the neutral pose, another frame here.)
TEST(CliPositions, AGlitchedFirstFrameIsNotTheNeutral) {
  TempDir dir;
  const std::string topology = source_path("configs/skeletons/h36m17.toml");
  Result<Skeleton> body = io::load_skeleton(topology);
  ASSERT_TRUE(body.ok()) << body.status().to_string();
  const int joints = body->num_joints();
  const Motion motion = mild_motion(*body, 4, 12);
  Poses poses = compute_poses(*body, motion);
  write_positions_csv(dir / "sound.csv", poses, motion.num_frames(), joints);
  const JointIndex hip = *body->find("LHip");
  poses.positions[static_cast<size_t>(hip)] = Vec3::Zero();  // frame 0
  write_positions_csv(dir / "glitched.csv", poses, motion.num_frames(), joints);

  const std::string target_path = data_path("skeletons/mixamo_layout.toml");
  Result<Skeleton> target = io::load_skeleton(target_path);
  ASSERT_TRUE(target.ok());
  const auto run = [&](const std::string& name) {
    return run_cli({"retarget", dir / (name + ".csv"), "-o", dir / (name + ".h5"), "--source-skeleton", topology,
                    "--target-skeleton", target_path});
  };
  EXPECT_EQ(run("sound").exit_code, 0);
  const CliResult glitched = run("glitched");
  EXPECT_EQ(glitched.exit_code, 0) << glitched.err;
  EXPECT_NE(glitched.err.find("warning: frame 0 has a bone far off its median length (a glitch?); frame "),
            std::string::npos)
      << glitched.err;
  const std::optional<io::ClipRecord> sound = read_only_clip(dir / "sound.h5", "sound");
  const std::optional<io::ClipRecord> other = read_only_clip(dir / "glitched.h5", "glitched");
  ASSERT_TRUE(sound && other);
  const auto nt = static_cast<size_t>(target->num_joints());
  const JointIndex hips = *target->find("mixamorig:Hips");
  for (const char* name : {"mixamorig:LeftUpLeg", "mixamorig:RightUpLeg", "mixamorig:Spine"}) {
    const JointIndex j = *target->find(name);
    for (long long f = 1; f < motion.num_frames(); ++f) {
      const size_t o = static_cast<size_t>(f) * nt;
      const Vec3 u = sound->positions[o + static_cast<size_t>(j)] - sound->positions[o + static_cast<size_t>(hips)];
      const Vec3 v = other->positions[o + static_cast<size_t>(j)] - other->positions[o + static_cast<size_t>(hips)];
      EXPECT_LT(std::atan2(u.cross(v).norm(), u.dot(v)), 0.5 * M_PI / 180) << name << " frame " << f;
    }
  }
  EXPECT_LT(metric(*other, "max_bone_length_error"), 1e-5);
}

// A positions clip's rest pose is one of its frames. One that starts seated (thighs
// level, shins upright) does not stand, and both bodies were measured by their bone
// chains instead (3% off here: Mixamo's chain counts its foot). The leg ratio is measured
// over the clip's standing frames: it lands as the same motion started standing does.
TEST(CliPositions, AClipThatStartsSeatedIsScaledByItsStandingLegs) {
  TempDir dir;
  const std::string topology = source_path("configs/skeletons/h36m17.toml");
  Result<Skeleton> body = io::load_skeleton(topology);
  ASSERT_TRUE(body.ok()) << body.status().to_string();
  const int joints = body->num_joints();
  const long long frames = 30;
  Motion standing = make_rest_motion(*body, frames, 30.0);
  for (long long f = 0; f < frames; ++f) standing.root_translations[static_cast<size_t>(f)] += Vec3(0, 0, 0.02 * f);
  Motion seated = standing;
  for (const char* side : {"L", "R"}) {
    seated.rotation(0, *body->find(std::string(side) + "Hip")) = Quat(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()));
    seated.rotation(0, *body->find(std::string(side) + "Knee")) = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
  }
  const double thigh = body->offset(*body->find("LKnee")).norm();
  seated.root_translations[0].y() -= thigh;  // feet stay on the floor
  write_positions_csv(dir / "standing.csv", compute_poses(*body, standing), frames, joints);
  write_positions_csv(dir / "seated.csv", compute_poses(*body, seated), frames, joints);

  const std::string target_path = data_path("skeletons/mixamo_layout.toml");
  Result<Skeleton> target = io::load_skeleton(target_path);
  ASSERT_TRUE(target.ok());
  std::vector<io::ClipRecord> clips;
  for (const std::string name : {"standing", "seated"}) {
    const std::vector<std::string> args = {"retarget", dir / (name + ".csv"), "-o", dir / (name + ".h5"),
                                           "--source-skeleton", topology, "--target-skeleton", target_path};
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << describe(args, r);
    std::optional<io::ClipRecord> clip = read_only_clip(dir / (name + ".h5"), name);
    ASSERT_TRUE(clip);
    clips.push_back(std::move(*clip));
  }
  EXPECT_NEAR(metric(clips[1], "leg_ratio"), metric(clips[0], "leg_ratio"), 0.01 * metric(clips[0], "leg_ratio"));
  const auto nt = static_cast<size_t>(target->num_joints());
  const JointIndex hips = *target->find("mixamorig:Hips");
  const double height = skeleton_height(*target);
  for (long long f = 1; f < frames; ++f) {
    const size_t i = static_cast<size_t>(f) * nt + static_cast<size_t>(hips);
    EXPECT_LE((clips[1].positions[i] - clips[0].positions[i]).norm(), 0.01 * height) << "frame " << f;
  }
}

}  // namespace
}  // namespace motionmill::test
