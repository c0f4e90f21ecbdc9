#include "io/library/file_clip_source.h"

#include <filesystem>
#include <map>

#include "engine/motion/world_turn.h"
#include "io/bvh/bvh_reader.h"
#include "io/common/text_file.h"
#include "io/common/sha256.h"
#include "io/positions/positions.h"
#include "io/positions/topology_columns.h"
#include "io/positions/upright_recovery.h"

namespace motionmill::io {

namespace {
std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// A BVH's up axis is the reader's guess (the legs over posed frames), which keeps only the
// axis: a BVH is turned only when told (source.up_axis "-y" etc.), since a clip derived
// from it ([target.scale]) is expected in the file's own frame, and exporters whose rest
// pose lies keep legs that mislead a sign. A file whose rest pose and poses both stand on
// their heads gets a warning that says how to turn it.
// `posed`: the reader's guess from the poses (BvhData::up), which set the skeleton's axis.
Status orient_bvh_clip(LoadedClip& clip, const UpAxisGuess& posed, const std::optional<UpAxisGuess>& forced) {
  if (!forced) {
    if (!posed.confident || posed.sign > 0) return {};  // the rest pose is asked only then
    const UpAxisGuess rest = guess_up_axis(clip.skeleton);
    if (!rest.confident || rest.sign > 0 || rest.axis != posed.axis) return {};
    const std::string axis(1, "xyz"[axis_index(posed.axis)]);
    clip.warnings.push_back(clip.task.source + ": warning: the legs point up the +" + axis +
                            " axis in the rest pose and the motion: exported upside down? source.up_axis = \"-" +
                            axis + "\" (--source-up -" + axis + ") turns it to stand");
    return {};
  }
  const UpAxisGuess up = *forced;
  SkeletonDesc desc = clip.skeleton.to_desc();
  desc.up_axis = up.axis;
  MOTIONMILL_ASSIGN_OR_RETURN(clip.skeleton, build_skeleton(desc));
  if (up.sign < 0) {
    const Quat turn = half_turn_after(up.axis);
    MOTIONMILL_ASSIGN_OR_RETURN(clip.skeleton, turn_skeleton(clip.skeleton, turn));
    turn_motion(clip.motion, turn);
  }
  return {};
}

}  // namespace

std::string clip_name_of(const std::string& path) { return std::filesystem::path(path).stem().string(); }

Result<FileClipSource> FileClipSource::create(std::vector<std::string> files, FileSourceOptions options) {
  FileClipSource source;
  source.options_ = std::move(options);
  std::map<std::string, std::string> seen;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string name = clip_name_of(files[i]);
    const std::string ext = lower_extension(files[i]);
    if (ext != ".bvh" && ext != ".npy" && ext != ".csv") {
      ErrorContext ctx;
      ctx.file = files[i];
      return Status(ErrorCode::kUnsupported, "unknown motion file type \"" + ext + "\" (expected .bvh, .npy or .csv)",
                    std::move(ctx));
    }
    if ((ext == ".npy" || ext == ".csv") && !source.options_.positions_topology) {
      ErrorContext ctx;
      ctx.file = files[i];
      return Status(ErrorCode::kConfig,
                    "joint positions need a topology: set [source] skeleton (or --source-skeleton)", std::move(ctx));
    }
    auto [it, inserted] = seen.emplace(name, files[i]);
    if (!inserted) {
      return error(ErrorCode::kConfig, "two files have the clip name \"" + name + "\": " + it->second + " and " +
                                           files[i] + " (clip names are file stems; rename one)");
    }
    source.tasks_.push_back({i, name, files[i]});
  }
  return source;
}

void FileClipSource::filter(const std::function<bool(size_t)>& keep) {
  std::vector<ClipTask> kept;
  for (ClipTask& t : tasks_) {
    if (keep(t.index)) kept.push_back(std::move(t));
  }
  tasks_ = std::move(kept);
}

Result<LoadedClip> FileClipSource::load(const ClipTask& task) const {
  MOTIONMILL_ASSIGN_OR_RETURN(const LargeVector<char> file, read_file_bytes(task.source));
  const std::string_view bytes(file.data(), file.size());
  LoadedClip clip;
  clip.task = task;
  clip.length_unit = options_.length_unit;
  const std::string ext = lower_extension(task.source);
  if (ext == ".bvh") {
    // The reader hashes the file as it parses it (source_sha256).
    BvhReadOptions read;
    read.hash_sha256 = true;
    Result<BvhData> bvh = parse_bvh(bytes, task.source, read);
    if (!bvh.ok()) return std::move(bvh).take_status();
    if (bvh->motion.num_frames() == 0) {
      // A hierarchy-only file is a valid target body (--target-bvh), not a clip to retarget.
      ErrorContext ctx;
      ctx.file = task.source;
      return Status(ErrorCode::kParse, "no frames (\"Frames: 0\"): nothing to retarget", std::move(ctx));
    }
    clip.source_sha256 = std::move(bvh->sha256);
    clip.skeleton = std::move(bvh->skeleton);
    clip.motion = std::move(bvh->motion);
    clip.warnings = std::move(bvh->warnings);
    MOTIONMILL_RETURN_IF_ERROR(orient_bvh_clip(clip, bvh->up, options_.source_up));
    return clip;
  }
  clip.source_sha256 = sha256_hex(bytes);
  Result<PositionsData> positions = ext == ".npy" ? parse_npy(bytes, task.source) : parse_csv(bytes, task.source);
  if (!positions.ok()) return std::move(positions).take_status();
  const SkeletonDesc& topology = *options_.positions_topology;
  if (positions->num_joints != static_cast<int>(topology.joints.size())) {
    ErrorContext ctx;
    ctx.file = task.source;
    return Status(ErrorCode::kBadStructure,
                  "has " + std::to_string(positions->num_joints) + " joints per frame, the topology " +
                      options_.topology_path + " has " + std::to_string(topology.joints.size()),
                  std::move(ctx));
  }
  if (positions->num_frames == 0) {
    ErrorContext ctx;
    ctx.file = task.source;
    return Status(ErrorCode::kParse, "no frames", std::move(ctx));
  }
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<size_t> columns,
                              topology_columns(topology, options_.positions_file_order, positions->joint_names,
                                               task.source, clip.warnings));
  select_columns(positions->positions, columns);
  // The first frame's bone directions are the neutral pose F_0 (the seed's convention),
  // unless its bones are off their lengths (then the most typical frame's), with each
  // bone's median length; the clip's up axis is guessed from its poses.
  Result<RecoveredMotion> upright =
      recover_upright(topology, positions->positions, options_.positions_fps, options_.source_up);
  if (!upright.ok()) return std::move(upright).take_status().with_file(task.source);
  RecoveredMotion& recovered = *upright;
  if (recovered.neutral_frame > 0)
    clip.warnings.push_back(task.source + ": warning: frame 0 has a bone far off its median length (a glitch?); " +
                            "frame " + std::to_string(recovered.neutral_frame) + " is the neutral pose");
  clip.skeleton = std::move(recovered.skeleton);
  clip.motion = std::move(recovered.motion);
  clip.rest_is_a_frame = true;
  double worst = 0;
  JointIndex worst_joint = 0;
  for (size_t j = 0; j < recovered.bone_length_variation.size(); ++j) {
    if (recovered.bone_length_variation[j] > worst) {
      worst = recovered.bone_length_variation[j];
      worst_joint = static_cast<JointIndex>(j);
    }
  }
  if (worst > 0.01) {
    clip.warnings.push_back(task.source + ": warning: bone lengths vary by up to " +
                            std::to_string(100.0 * worst) + "% over the clip (joint \"" +
                            clip.skeleton.joint_name(worst_joint) +
                            "\"); each bone's median length is used");
  }
  return clip;
}

}  // namespace motionmill::io
