// `motionmill inspect FILE.(bvh|npy|csv|h5|toml)`: what is in a motion file, a skeleton file or
// an archive.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

#include "engine/math/euler.h"
#include "engine/rig/rig_inference.h"
#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/builtin_rigs.h"
#include "io/config/skeleton_file.h"
#include "io/hdf5/archive_summary.h"
#include "io/library/file_clip_source.h"
#include "io/library/job_setup.h"
#include "tools/motionmill/commands.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

const char* channel_name(io::BvhChannel c) {
  switch (c) {
    case io::BvhChannel::kXposition: return "Xposition";
    case io::BvhChannel::kYposition: return "Yposition";
    case io::BvhChannel::kZposition: return "Zposition";
    case io::BvhChannel::kXrotation: return "Xrotation";
    case io::BvhChannel::kYrotation: return "Yrotation";
    case io::BvhChannel::kZrotation: return "Zrotation";
  }
  return "?";
}

// Sizes of the rest pose and the rig a run without a rig file would pair it through.
void print_body(const Skeleton& s) {
  if (rest_pose_stands(s)) {
    std::printf("  height: %.6g, leg length: %.6g (file units)\n", skeleton_height(s), leg_length(s));
  } else {
    std::printf("  rest pose does not stand along the up axis; leg length (bone lengths): %.6g (file units)\n",
                leg_length(s));
  }
  // The preset a run without a rig would pair this file through (rig_inference.h).
  Result<std::vector<Rig>> known = io::builtin_rigs();
  const std::optional<InferredRig> rig = known.ok() ? infer_rig(s, *known) : std::nullopt;
  std::printf("  rig (inferred from joint names): %s\n",
              rig ? rig->describe().c_str() : "none of the shipped presets (give a rig file)");
  if (rig && rig->from_hierarchy) {
    // Guessed names deserve a look: a rig file with these lines, corrected, takes over.
    std::printf("  canonical keys (a rig file's [map] may correct them):");
    for (const auto& [key, joint] : rig->rig.map) std::printf(" %s=\"%s\"", key.c_str(), joint.c_str());
    std::printf("\n");
  }
}

// One line per joint: offset, then whatever `extra` prints (a BVH's channels), End Site.
void print_hierarchy(const Skeleton& s, const std::function<void(JointIndex)>& extra) {
  std::printf("  hierarchy:\n");
  std::vector<int> depth(static_cast<size_t>(s.num_joints()), 0);
  for (JointIndex j = 0; j < s.num_joints(); ++j) {
    if (j > 0) depth[static_cast<size_t>(j)] = depth[static_cast<size_t>(s.parent(j))] + 1;
    const Vec3& o = s.offset(j);
    // Indentation stops at 32 levels (a 100k-joint chain printed 10 GB of spaces).
    constexpr int kMaxIndent = 32;
    const int d = depth[static_cast<size_t>(j)];
    std::printf("    %*s%s%s  offset (%.6g %.6g %.6g)", 2 * std::min(d, kMaxIndent), "",
                d > kMaxIndent ? ("[depth " + std::to_string(d) + "] ").c_str() : "", s.joint_name(j).c_str(), o.x(),
                o.y(), o.z());
    extra(j);
    if (s.end_site(j)) std::printf("  + End Site");
    std::printf("\n");
  }
}

// A skeleton file (DESIGN §10): a target body or a positions topology.
int inspect_skeleton_file(const std::string& path) {
  Result<Skeleton> s = io::load_skeleton(path);
  bool column_order = false;
  if (!s.ok()) {
    // A positions topology may list its joints in its dataset's column order.
    Result<io::PositionsTopology> topology = io::load_positions_topology(path);
    if (topology.ok() && !topology->file_order.empty()) {
      s = build_skeleton(topology->skeleton);
      column_order = true;
    }
  }
  if (!s.ok()) {
    print_error(s.status());
    return 2;
  }
  std::printf("%s: skeleton file\n", path.c_str());
  if (column_order)
    std::printf("  joints listed in a dataset's column order, not parents first: a positions topology "
                "(--source-skeleton), shown parents first\n");
  std::printf("  joints: %d\n", s->num_joints());
  std::printf("  up axis: +%c\n", "xyz"[axis_index(s->up_axis())]);
  print_body(*s);
  print_hierarchy(*s, [](JointIndex) {});
  return 0;
}

int inspect_bvh(const std::string& path) {
  Result<io::BvhData> bvh = io::read_bvh(path);
  if (!bvh.ok()) {
    print_error(bvh.status());
    return 2;
  }
  for (const std::string& w : bvh->warnings) std::cerr << w << "\n";
  const Skeleton& s = bvh->skeleton;
  // The guess the reader made from posed frames (a rest pose that lies along +X says
  // nothing about which way the motion stands).
  const UpAxisGuess& up = bvh->up;
  const char* axes = "xyz";
  size_t channels = 0;
  for (const auto& c : bvh->channels) channels += c.channels.size();
  std::printf("%s: BVH\n", path.c_str());
  std::printf("  joints: %d (%zu channels per frame)\n", s.num_joints(), channels);
  std::printf("  frames: %lld, frame time %.10g s (%.6g fps), duration %.3f s\n", bvh->motion.num_frames(),
              bvh->frame_time, bvh->motion.fps, static_cast<double>(bvh->motion.num_frames()) * bvh->frame_time);
  std::printf("  up axis (guessed): %s%c%s\n", up.sign < 0 ? "-" : "+", axes[axis_index(up.axis)],
              up.confident ? "" : " (low confidence)");
  print_body(s);
  if (bvh->motion.has_joint_translations()) {
    std::printf("  per-frame translations on:");
    for (JointIndex j = 0; j < s.num_joints(); ++j)
      if (bvh->motion.translation_animated[static_cast<size_t>(j)]) std::printf(" %s", s.joint_name(j).c_str());
    std::printf("\n");
  }
  print_hierarchy(s, [&](JointIndex j) {
    std::printf("  channels");
    for (io::BvhChannel c : bvh->channels[static_cast<size_t>(j)].channels) std::printf(" %s", channel_name(c));
    if (bvh->channels[static_cast<size_t>(j)].channels.empty()) std::printf(" (none)");
  });
  return 0;
}

struct InspectArgs {
  std::string path, skeleton, up = "auto";
  double fps = 30.0;
};

// A positions file as a run reads it (io/library/file_clip_source.h): the columns picked,
// the up axis guessed, the bones at their median lengths, the neutral pose recovered.
int inspect_positions(const InspectArgs& a) {
  if (a.skeleton.empty()) {
    std::cerr << a.path << ": error: joint positions need their topology: give --skeleton T.toml\n";
    return 2;
  }
  io::JobSpec job;  // the source table only, as `retarget --source-skeleton` fills it
  job.source.skeleton = a.skeleton;
  job.source.up_axis = a.up;
  job.source.fps = a.fps;
  job.target.has_scale = true;
  Result<io::PreparedJob> prepared = io::prepare_job(job);
  if (!prepared.ok()) {
    print_error(prepared.status());
    return 2;
  }
  Result<io::FileClipSource> source = io::FileClipSource::create({a.path}, prepared->source);
  if (!source.ok()) {
    print_error(source.status());
    return 2;
  }
  Result<LoadedClip> clip = source->load(source->tasks().front());
  if (!clip.ok()) {
    print_error(clip.status());
    return 2;
  }
  for (const std::string& w : clip->warnings) std::cerr << w << "\n";
  const Skeleton& s = clip->skeleton;
  std::printf("%s: joint positions\n", a.path.c_str());
  std::printf("  joints: %d (topology %s)\n", s.num_joints(), a.skeleton.c_str());
  std::printf("  frames: %lld at %.6g fps (%s), duration %.3f s\n", clip->motion.num_frames(), clip->motion.fps,
              a.fps == 30.0 ? "the default: positions files carry none, --fps sets it" : "--fps",
              static_cast<double>(clip->motion.num_frames()) / clip->motion.fps);
  std::printf("  up axis: +%c (%s)\n", "xyz"[axis_index(s.up_axis())],
              a.up == "auto" ? "guessed from the poses; a Y-down clip is turned to stand" : "--up");
  std::printf("  neutral pose: frame 0's bone directions (another frame's if a warning says so), each bone at its "
              "median length\n");
  print_body(s);
  print_hierarchy(s, [](JointIndex) {});
  return 0;
}

int inspect(const InspectArgs& a) {
  const std::string& path = a.path;
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".bvh") return inspect_bvh(path);
  if (ext == ".npy" || ext == ".csv") return inspect_positions(a);
  if (ext == ".toml") return inspect_skeleton_file(path);
  if (ext == ".h5" || ext == ".hdf5" || ext == ".partial") {
    Result<std::string> summary = io::summarize_archive(path);
    if (!summary.ok()) {
      print_error(summary.status());
      return 2;
    }
    std::cout << *summary;
    return 0;
  }
  std::cerr << path << ": error: unknown file type (expected .bvh, .npy, .csv, .h5 or a skeleton .toml)\n";
  return 2;
}

}  // namespace

void add_inspect_command(CLI::App& app, ExitCode& exit_code) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* cmd = app.add_subcommand("inspect",
                                     "Show a BVH or positions file's skeleton and motion, a skeleton file's body, "
                                     "or an archive's contents");
  cmd->add_option("file", args->path, "A .bvh, .npy/.csv (with --skeleton), .h5 or skeleton .toml file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--skeleton", args->skeleton, "Topology of a .npy/.csv positions file (as --source-skeleton)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--up", args->up, "Up axis of a positions file (as --source-up): auto | y | z | x | -y | -z | -x")
      ->check(CLI::IsMember({"auto", "x", "y", "z", "-x", "-y", "-z"}));
  cmd->add_option("--fps", args->fps, "Frame rate of a positions file (as --source-fps; default 30)")
      ->check(CLI::Range(0.001, 1e5));
  cmd->callback([args, &exit_code] { exit_code.value = inspect(*args); });
}

}  // namespace motionmill::cli
