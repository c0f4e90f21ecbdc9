#include "io/library/job_setup.h"

#include <filesystem>

#include "io/bvh/bvh_reader.h"
#include "io/config/builtin_rigs.h"
#include "io/config/rig_file.h"
#include "io/config/skeleton_file.h"

namespace motionmill::io {

namespace {
std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }
}  // namespace

Result<TargetSpecification> load_target(const TargetSpec& t, const std::optional<Rig>& source_rig) {
  TargetSpecification spec;
  if (!t.rig.empty()) {
    MOTIONMILL_ASSIGN_OR_RETURN(Rig rig, load_rig(t.rig));
    spec.rig = std::move(rig);
  }
  if (t.neutral != "rest") {
    ErrorContext ctx;
    ctx.dataset = "target.neutral";
    return Status(ErrorCode::kUnsupported,
                  "target.neutral = \"" + t.neutral + "\" is not supported yet; the target's rest pose is its neutral",
                  std::move(ctx));
  }
  if (!t.bvh.empty()) {
    MOTIONMILL_ASSIGN_OR_RETURN(BvhData bvh, read_bvh(t.bvh));
    spec.skeleton = std::move(bvh.skeleton);
    spec.name = stem(t.bvh);
  } else if (!t.skeleton.empty()) {
    MOTIONMILL_ASSIGN_OR_RETURN(Skeleton skeleton, load_skeleton(t.skeleton));
    spec.name = skeleton.name().empty() ? stem(t.skeleton) : skeleton.name();
    spec.skeleton = std::move(skeleton);
  } else {
    ScaleSpec scale;
    scale.default_factor = t.scale_default;
    scale.entries = t.scale;
    spec.scale = std::move(scale);
    spec.name = "scaled";
    if (!spec.rig && source_rig) spec.rig = source_rig;
  }
  if (spec.skeleton && spec.rig) {
    // The rig's up axis is the target's (files carry none; the reader only guesses).
    SkeletonDesc desc = spec.skeleton->to_desc();
    desc.up_axis = spec.rig->up_axis;
    MOTIONMILL_ASSIGN_OR_RETURN(Skeleton rebuilt, build_skeleton(desc));
    spec.skeleton = std::move(rebuilt);
  }
  return spec;
}

Result<PreparedJob> prepare_job(const JobSpec& job) {
  PreparedJob out;
  PipelineOptions& p = out.pipeline;
  if (!job.source.rig.empty()) {
    MOTIONMILL_ASSIGN_OR_RETURN(Rig rig, load_rig(job.source.rig));
    out.source.length_unit = rig.length_unit;
    p.source_rig = std::move(rig);
  }
  if (!job.source.skeleton.empty()) {
    // A dataset's column order need not put parents first (Kinect v2, NTU RGB+D): the
    // topology comes parents first and each clip's columns follow (io/positions/topology_columns.h).
    MOTIONMILL_ASSIGN_OR_RETURN(PositionsTopology topology, load_positions_topology(job.source.skeleton));
    out.source.positions_file_order = std::move(topology.file_order);
    out.source.positions_topology = std::move(topology.skeleton);
    out.source.topology_path = job.source.skeleton;
  }
  MOTIONMILL_ASSIGN_OR_RETURN(p.target, load_target(job.target, p.source_rig));
  MOTIONMILL_ASSIGN_OR_RETURN(p.known_rigs, builtin_rigs());

  p.retarget.rest_alignment =
      job.retarget.rest_alignment == "none" ? RestAlignment::kNone : RestAlignment::kBoneDirection;
  if (job.retarget.root_translation == "copy") {
    p.retarget.root.kind = RootMode::Kind::kCopy;
  } else if (job.retarget.root_translation == "scale") {
    p.retarget.root.kind = RootMode::Kind::kAxisScale;
    p.retarget.root.axis_scale = Vec3(job.retarget.root_scale[0], job.retarget.root_scale[1], job.retarget.root_scale[2]);
  } else {
    p.retarget.root.kind = RootMode::Kind::kLegRatio;
  }
  p.retarget.reference_neutral_first_frame = job.source.neutral == "first_frame";
  out.source.positions_fps = job.source.fps;
  if (job.source.up_axis != "auto") {
    const std::string& a = job.source.up_axis;
    UpAxisGuess up;
    up.sign = a[0] == '-' ? -1 : 1;
    const char letter = a.back();
    up.axis = letter == 'x' ? Axis::kX : (letter == 'z' ? Axis::kZ : Axis::kY);
    up.confident = true;
    out.source.source_up = up;
  }

  if (job.contacts.enabled) {
    p.contacts.feet = job.contacts.feet;
    p.contacts.foot_height = job.contacts.foot_height;
    p.contacts.foot_speed = job.contacts.foot_speed;
    p.contacts.pairs = job.contacts.pairs;
    p.contacts.pair_distance = job.contacts.pair_distance;
  }
  for (const ConstraintSpec& c : job.constraints) {
    ConstraintRequest r;
    r.clip = c.clip;
    r.type = c.type == "touch"   ? ConstraintType::kTouch
             : c.type == "plant" ? ConstraintType::kPlant
             : c.type == "floor" ? ConstraintType::kFloor
                                 : ConstraintType::kPin;
    r.joints = c.joints;
    r.first = c.has_frames ? c.first : 0;
    r.last = c.has_frames ? c.last : -1;
    r.weight = c.weight;
    r.meet_at_reference = c.target == "reference";
    if (!c.distance_from_reference) r.distance = c.distance;
    r.point = Vec3(c.point[0], c.point[1], c.point[2]);
    p.constraints.push_back(std::move(r));
  }
  p.solver.method = job.solver.method == "gradient_descent" ? SolverOptions::Method::kGradientDescent
                                                            : SolverOptions::Method::kLevenbergMarquardt;
  p.solver.mode = job.solver.mode == "hard" ? SolverOptions::Mode::kHard : SolverOptions::Mode::kSoft;
  p.solver.lambda = job.solver.lambda;
  p.solver.max_iterations = job.solver.max_iterations;
  p.solver.tolerance = job.solver.tolerance;
  p.blend_frames = job.solver.blend_frames;
  p.positions = job.output.positions;

  const std::string hash = config_hash(job);
  out.archive.compression = job.output.compression;
  out.archive.job_config = job.text;
  out.archive.config_hash = hash;
  out.sink.positions = job.output.positions;
  out.sink.bvh_dir = job.output.bvh_dir;
  out.sink.config_hash = hash;
  return out;
}

}  // namespace motionmill::io
