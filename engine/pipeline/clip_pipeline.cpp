#include "engine/pipeline/clip_pipeline.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <iterator>

#include "engine/constraints/clip_constraints.h"
#include "engine/kinematics/fk.h"
#include "engine/metrics/constraint_metrics.h"
#include "engine/metrics/retarget_metrics.h"
#include "engine/retarget/transfer.h"
#include "engine/rig/mapping.h"
#include "engine/rig/rig_inference.h"
#include "engine/skeleton/measure.h"
#include "engine/solver/refine_clip.h"
#include "engine/solver/solve_frame.h"

namespace motionmill {

namespace {

using Clock = std::chrono::steady_clock;

// Runs fn(FrameRange) over [0, frames) in blocks of `grain`; the first error wins
// (by block order, so the reported error does not depend on scheduling).
template <class Fn>
Status for_frame_blocks(long long frames, long long grain, Fn&& fn) {
  if (frames <= 0) return {};
  const long long blocks = (frames + grain - 1) / grain;
  std::vector<Status> statuses(static_cast<size_t>(blocks));
  tbb::parallel_for(tbb::blocked_range<long long>(0, blocks, 1), [&](const tbb::blocked_range<long long>& r) {
    for (long long b = r.begin(); b != r.end(); ++b) {
      const long long first = b * grain;
      statuses[static_cast<size_t>(b)] = fn(FrameRange{first, std::min(grain, frames - first)});
    }
  });
  for (Status& s : statuses) {
    if (!s.ok()) return std::move(s);
  }
  return {};
}

// `with_rotations` false: positions only (global_rotations stays empty). `after_block`, if
// set, runs on each block's frames right after their FK (while they are in cache).
using BlockHook = std::function<void(const Poses&, FrameRange)>;
Result<Poses> parallel_poses(const Skeleton& skeleton, const Motion& motion, long long grain,
                             bool with_rotations = true, const BlockHook& after_block = {}) {
  Poses poses;
  poses.num_joints = skeleton.num_joints();
  const auto j = static_cast<size_t>(skeleton.num_joints());
  const size_t total = static_cast<size_t>(motion.num_frames()) * j;
  if (with_rotations) poses.global_rotations.resize(total);
  poses.positions.resize(total);
  Status st = for_frame_blocks(motion.num_frames(), grain, [&](FrameRange r) {
    const size_t o = static_cast<size_t>(r.first) * j, n = static_cast<size_t>(r.count) * j;
    const std::span<Quat> rotations =
        with_rotations ? std::span<Quat>(poses.global_rotations).subspan(o, n) : std::span<Quat>();
    Status fk = forward_kinematics_batched(skeleton, motion, r, rotations, std::span<Vec3>(poses.positions).subspan(o, n));
    if (fk.ok() && after_block) after_block(poses, r);
    return fk;
  });
  if (!st.ok()) return st;
  return poses;
}

// A fingerprint of a skeleton: plans are shared by clips whose skeletons are identical.
bool same_skeleton(const Skeleton& a, const Skeleton& b) {
  if (a.num_joints() != b.num_joints()) return false;
  for (JointIndex j = 0; j < a.num_joints(); ++j) {
    if (a.joint_name(j) != b.joint_name(j) || a.parent(j) != b.parent(j) || a.offset(j) != b.offset(j))
      return false;
  }
  return true;
}

// 8 hex digits of FNV-1a over names, parents and offset bits: equal skeletons give equal
// names in every run, shard and thread count.
std::string skeleton_fingerprint(const Skeleton& s) {
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&h](const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  };
  for (JointIndex j = 0; j < s.num_joints(); ++j) {
    const std::string& name = s.joint_name(j);
    mix(name.data(), name.size() + 1);
    const JointIndex parent = s.parent(j);
    mix(&parent, sizeof parent);
    for (int c = 0; c < 3; ++c) {
      const double v = s.offset(j)[c] == 0.0 ? 0.0 : s.offset(j)[c];  // -0 == 0
      mix(&v, sizeof v);
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string(hex, 8);
}

bool clip_matches(const std::string& pattern, const std::string& name) {
  return pattern == "*" || pattern == name;
}

// Target joint by its own name, else by canonical key through the target's rig/names.
Result<JointIndex> resolve_target_joint(const Skeleton& target, const Rig* target_rig, const std::string& name) {
  if (auto j = target.find(name)) return *j;
  if (target_rig) {
    for (const auto& [key, joint] : target_rig->map) {
      if (key == name) {
        if (auto j = target.find(joint)) return *j;
      }
    }
  }
  std::vector<std::string> candidates(target.names().begin(), target.names().end());
  if (target_rig)
    for (const auto& entry : target_rig->map) candidates.push_back(entry.first);
  const std::vector<std::string> close = closest_names(name, candidates);
  std::string msg = "no joint or canonical key \"" + name + "\" in the target skeleton";
  if (!close.empty()) {
    msg += " (closest:";
    for (size_t i = 0; i < close.size(); ++i) msg += (i ? ", " : " ") + close[i];
    msg += ")";
  }
  return error(ErrorCode::kNotFound, msg);
}

void add_constraint_metrics(const ConstraintMetrics& m, std::vector<std::pair<std::string, double>>& out) {
  out.emplace_back("constraint_max_residual", m.max_residual);
  for (const auto& [type, value] : m.max_residual_by_type) out.emplace_back("constraint_max_residual_" + type, value);
  out.emplace_back("solve_mean_deviation_deg", m.mean_deviation_deg);
  out.emplace_back("solve_max_deviation_deg", m.max_deviation_deg);
  out.emplace_back("foot_skate_before", m.foot_skate_before);
  out.emplace_back("foot_skate_after", m.foot_skate_after);
  out.emplace_back("max_floor_penetration", m.max_floor_penetration);
  out.emplace_back("jitter_ratio", m.jitter_ratio);
  out.emplace_back("solver_mean_iterations", m.mean_iterations);
  out.emplace_back("solver_max_iterations", static_cast<double>(m.max_iterations));
  out.emplace_back("solver_non_converged_frames", static_cast<double>(m.non_converged_frames));
  out.emplace_back("constrained_frames", static_cast<double>(m.constrained_frames));
}

// What each constraint enforced: its span and the per-frame residual over the span.
void add_constraint_summaries(const Skeleton& target, const ClipConstraints& cc,
                              const Poses& refined, std::vector<ConstraintSummary>& out) {
  const std::span<const Constraint> list = cc.constraints();
  for (size_t i = 0; i < list.size(); ++i) {
    const Constraint& c = list[i];
    ConstraintSummary s;
    s.type = constraint_type_name(c.type);
    for (JointIndex j : c.joints) s.joints.push_back(target.joint_name(j));
    s.first = c.first;
    s.last = c.last;
    s.weight = c.weight;
    s.detected = c.detected;
    std::vector<float> residual;
    residual.reserve(static_cast<size_t>(c.last - c.first + 1));
    double worst = 0;
    for (long long f = c.first; f <= c.last && f < cc.num_frames(); ++f) {
      double r = 0;
      for (const FrameTerm& t : cc.terms(f)) {
        if (t.constraint != static_cast<int>(i)) continue;
        const Vec3& x = refined.position(f, t.joint);
        const double e = t.kind == TermKind::kPoint ? (x - t.target).norm()
                                                    : std::max(0.0, t.level - t.normal.dot(x));
        r = std::max(r, e);
      }
      worst = std::max(worst, r);
      residual.push_back(static_cast<float>(r));
    }
    s.attrs.emplace_back("max_residual", worst);
    s.series.emplace_back("residual", std::move(residual));
    out.push_back(std::move(s));
  }
}

// A mapping that leaves most of the target, or a whole leg, following no reference joint:
// the run goes on (those joints keep their rest pose), but a user whose two rigs name their
// joints differently must hear it (Bandai-Namco-style names onto a Mixamo body mapped the
// spine and head only).
std::optional<std::string> sparse_mapping_warning(const Skeleton& target, const JointMapping& m) {
  const int mapped = m.num_mapped(), joints = target.num_joints();
  std::string what;
  if (mapped < std::min(8, joints / 2)) {
    what = "most of the target follows no reference joint";
  } else if (const std::optional<std::array<JointIndex, 2>> legs = leg_branches(target)) {
    for (const JointIndex leg : *legs) {
      const std::vector<char> in_leg = subtree_mask(target, leg);
      bool any = false;
      for (JointIndex j = leg; j < joints; ++j) any = any || (in_leg[static_cast<size_t>(j)] && m.is_mapped(j));
      if (!any) what = "the target's leg from \"" + target.joint_name(leg) + "\" follows no reference joint";
    }
  }
  if (what.empty()) return std::nullopt;
  return "warning: " + what + " (" + std::to_string(mapped) + " of " + std::to_string(joints) +
         " mapped; the rest keep their rest pose): give a rig for each side (--source-rig, --target-rig-map) "
         "if their joint names differ";
}

}  // namespace

RetargetPipeline::RetargetPipeline(PipelineOptions options) : options_(std::move(options)) {}

Result<const RetargetPipeline::PlanEntry*> RetargetPipeline::plan_for(const Skeleton& reference,
                                                                      const Motion& motion, bool rest_is_a_frame,
                                                                      std::vector<std::string>& notes) const {
  const bool per_clip = options_.retarget.reference_neutral_first_frame || rest_is_a_frame;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!per_clip) {
    for (const auto& e : plans_) {
      if (same_skeleton(e->reference, reference)) return e.get();
    }
  }
  auto entry = std::make_unique<PlanEntry>();
  entry->reference = reference;
  // A side given without a rig may still follow a known preset's names (rig_inference.h).
  const Rig* given_source = options_.source_rig ? &*options_.source_rig : nullptr;
  std::optional<InferredRig> inferred_source;
  if (!given_source) inferred_source = infer_rig(reference, options_.known_rigs);
  const Rig* source_names = given_source ? given_source : inferred_source ? &inferred_source->rig : nullptr;

  std::optional<Result<JointMapping>> mapping;
  if (options_.target.skeleton) {
    entry->target = std::make_unique<Skeleton>(*options_.target.skeleton);
    entry->target_name = options_.target.name;
    const Rig* given_target = options_.target.rig ? &*options_.target.rig : nullptr;
    std::optional<InferredRig> inferred_target;
    if (!given_target) inferred_target = infer_rig(*entry->target, options_.known_rigs);
    const Rig* target_names = given_target ? given_target : inferred_target ? &inferred_target->rig : nullptr;
    if (target_names) entry->target_rig = *target_names;
    mapping = map_joints(reference, given_source, *entry->target, given_target);
    // An inferred preset pairs the two bodies when it maps more target joints than the rigs
    // as given (or the names alone): two rigs of one family keep their identical names,
    // fingers and all; two families pair through canonical keys; a file of canonical names
    // pairs with a preset's keys on the other side.
    const auto side = [](const Rig* rig, const std::optional<InferredRig>& inferred) {
      if (rig == nullptr) return std::string("joint names");
      return inferred ? "inferred " + inferred->describe() : "given " + rig->name;
    };
    const std::pair<const Rig*, const Rig*> candidates[] = {
        {source_names, target_names}, {source_names, given_target}, {given_source, target_names}};
    std::string pairing;
    for (size_t i = 0; i < std::size(candidates); ++i) {
      const auto [s, t] = candidates[i];
      if ((s == given_source && t == given_target) || (s == nullptr && t == nullptr)) continue;
      if (std::find(candidates, candidates + i, candidates[i]) != candidates + i) continue;  // tried already
      Result<JointMapping> through = map_joints(reference, s, *entry->target, t);
      if (!through.ok() || (mapping->ok() && through->num_mapped() <= (*mapping)->num_mapped())) continue;
      pairing = "joints paired through rig presets (reference: " +
                side(s, s == given_source ? std::nullopt : inferred_source) +
                "; target: " + side(t, t == given_target ? std::nullopt : inferred_target) + "), " +
                std::to_string(through->num_mapped()) + " target joints mapped; give a rig to choose another";
      mapping = std::move(through);
    }
    if (!pairing.empty()) notes.push_back("note: " + std::move(pairing));
  } else {
    const ScaleSpec spec = options_.target.scale.value_or(ScaleSpec{});
    MOTIONMILL_ASSIGN_OR_RETURN(Skeleton scaled, scale_skeleton(entry->reference, source_names, spec));
    if (inferred_source && !spec.entries.empty())
      notes.push_back("note: scale groups resolved through rig preset inferred from joint names: " +
                      inferred_source->describe());
    entry->target = std::make_unique<Skeleton>(std::move(scaled));
    // One archive skeleton per distinct scaled body, named by its content: a name taken
    // from the order plans are made would depend on thread scheduling, and a resumed run
    // or another shard would give the same name to a different body (merge/resume fail).
    entry->target_name = options_.target.name + "_" + skeleton_fingerprint(*entry->target);
    if (source_names) entry->target_rig = *source_names;  // same names as the reference
    mapping = map_joints(entry->reference, given_source, *entry->target, given_source);
  }
  if (!mapping->ok()) return std::move(*mapping).take_status();
  if (std::optional<std::string> w = sparse_mapping_warning(*entry->target, **mapping)) notes.push_back(*w);
  RetargetOptions retarget = options_.retarget;
  retarget.reference_rest_is_a_frame = rest_is_a_frame;
  MOTIONMILL_ASSIGN_OR_RETURN(entry->plan, build_plan(entry->reference, *entry->target, std::move(*mapping).value(),
                                                       retarget, &motion));
  plans_.push_back(std::move(entry));
  return plans_.back().get();
}

Result<ProcessedClip> RetargetPipeline::process(LoadedClip&& clip) const {
  ProcessedClip out;
  out.task = clip.task;
  out.source_sha256 = clip.source_sha256;
  out.length_unit = clip.length_unit;
  out.warnings = clip.warnings;
  const long long frames = clip.motion.num_frames();
  const long long grain = std::max<long long>(1, options_.frame_grain);
  const auto fail = [&](Status st) { return std::move(st).with_clip(clip.task.name); };

  MOTIONMILL_RETURN_IF_ERROR(validate_motion(clip.skeleton, clip.motion));

  std::vector<std::string> notes;
  Result<const PlanEntry*> entry_or = plan_for(clip.skeleton, clip.motion, clip.rest_is_a_frame, notes);
  if (!entry_or.ok()) return fail(std::move(entry_or).take_status());
  for (const std::string& n : notes) out.warnings.push_back(clip.task.source + ": " + n);
  const PlanEntry& entry = **entry_or;
  const RetargetPlan& plan = entry.plan;
  const Skeleton& target = *entry.target;
  const Rig* target_rig = entry.target_rig ? &*entry.target_rig : nullptr;
  out.target = entry.target.get();
  out.skeleton_name = entry.target_name;

  // The reference's poses, and each frame's lowest point for the ground estimate measured
  // on each block as soon as it is computed (a separate pass read every pose back).
  auto t0 = Clock::now();
  std::vector<double> lowest(static_cast<size_t>(frames));
  const BlockHook measure_lowest = [&](const Poses& poses, FrameRange r) {
    frame_lowest_points(plan, poses, r, std::span<double>(lowest).subspan(static_cast<size_t>(r.first)));
  };
  Result<Poses> reference_poses = parallel_poses(clip.skeleton, clip.motion, grain, true, measure_lowest);
  if (!reference_poses.ok()) return fail(std::move(reference_poses).take_status());
  out.seconds.reference_fk = seconds_since(t0);

  // Memory of a long clip: its [frames x joints] arrays are released as soon as nothing
  // reads them, so that the next one reuses the mapping (LargeVector's cache) instead of
  // faulting in fresh pages. bone_direction reads the reference's rotations from its poses:
  // its local rotations go now, and the target's rotations take their place.
  if (plan.options.rest_alignment == RestAlignment::kBoneDirection)
    LargeVector<Quat>().swap(clip.motion.local_rotations);

  // Transfer.
  t0 = Clock::now();
  const ClipGround ground = ground_from_lowest(std::move(lowest));
  out.motion = make_target_motion(plan, clip.motion);
  Status st = for_frame_blocks(frames, grain, [&](FrameRange r) {
    return transfer(plan, clip.motion, *reference_poses, ground, r, out.motion);
  });
  if (!st.ok()) return fail(std::move(st));
  // Nothing below reads the reference's rotations (local or global) or its joint
  // translations; the target's positions take their place. With the release above, a
  // 200k-frame clip's peak RSS is 560 MiB instead of 889, and its target rotations and
  // positions (350 MB) reuse pages instead of faulting in fresh ones.
  LargeVector<Quat>().swap(clip.motion.local_rotations);
  LargeVector<Vec3>().swap(clip.motion.joint_translations);
  LargeVector<Quat>().swap(reference_poses->global_rotations);
  out.seconds.transfer = seconds_since(t0);

  // Of the target's poses only positions are used (constraints, metrics, the archive):
  // its global rotations are not computed (a long clip: 32 bytes per joint and frame less
  // to write and first-touch).
  t0 = Clock::now();
  Result<Poses> unconstrained = parallel_poses(target, out.motion, grain, /*with_rotations=*/false);
  if (!unconstrained.ok()) return fail(std::move(unconstrained).take_status());
  out.seconds.target_fk = seconds_since(t0);

  // Constraints: explicit requests for this clip, then detected contacts.
  t0 = Clock::now();
  std::vector<Constraint> constraints;
  for (const ConstraintRequest& req : options_.constraints) {
    if (!clip_matches(req.clip, clip.task.name)) continue;
    Constraint c;
    c.type = req.type;
    c.weight = req.weight;
    c.meet_at_reference = req.meet_at_reference;
    c.distance = req.distance;
    c.point = req.point;
    c.first = std::clamp<long long>(req.first, 0, std::max<long long>(0, frames - 1));
    c.last = req.last < 0 ? frames - 1 : std::min(req.last, frames - 1);
    for (const std::string& name : req.joints) {
      Result<JointIndex> j = resolve_target_joint(target, target_rig, name);
      if (!j.ok()) return fail(std::move(j).take_status());
      c.joints.push_back(*j);
    }
    if (frames > 0 && req.first < frames) constraints.push_back(std::move(c));
  }
  const ContactRequest& cr = options_.contacts;
  if (cr.feet || !cr.pairs.empty()) {
    ContactDetectionOptions detect;
    detect.feet = cr.feet;
    detect.foot_height = cr.foot_height;
    detect.foot_speed = cr.foot_speed;
    detect.pair_distance = cr.pair_distance;
    for (const auto& pair : cr.pairs) {
      Result<JointIndex> a = resolve_target_joint(target, target_rig, pair[0]);
      if (!a.ok()) return fail(std::move(a).take_status());
      Result<JointIndex> b = resolve_target_joint(target, target_rig, pair[1]);
      if (!b.ok()) return fail(std::move(b).take_status());
      detect.pairs.push_back({*a, *b});
    }
    std::vector<JointIndex> feet;
    for (const char* key : {"LeftFoot", "RightFoot", "LeftToes", "RightToes"}) {
      Result<JointIndex> j = resolve_target_joint(target, target_rig, key);
      if (j.ok()) feet.push_back(*j);
    }
    if (feet.empty()) feet = guess_foot_joints(target);
    std::vector<Constraint> detected = detect_contacts(clip.skeleton, *reference_poses, clip.motion.fps,
                                                       plan.mapping.reference_of_target, target, feet, detect);
    for (Constraint& c : detected) constraints.push_back(std::move(c));
  }
  out.seconds.detect = seconds_since(t0);

  std::vector<SolveReport> reports;
  Poses final_poses;
  if (!constraints.empty()) {
    t0 = Clock::now();
    const RootMap root_map = make_root_map(plan, ground);
    LargeVector<Vec3> mapped_reference(reference_poses->positions.size());
    for (size_t i = 0; i < mapped_reference.size(); ++i)
      mapped_reference[i] = root_map.apply_shape(reference_poses->positions[i]);
    ConstraintContext ctx;
    ctx.target = &target;
    ctx.unconstrained_target = &*unconstrained;
    ctx.reference = &*reference_poses;
    ctx.reference_of_target = plan.mapping.reference_of_target;
    ctx.reference_mapped_positions = mapped_reference;
    ctx.reference_placement = root_map.placement();
    ctx.standing_rotations = target_standing_rotations(plan);
    ctx.floor_height = root_map.target_floor;
    ctx.up_axis = target.up_axis();
    ctx.blend_frames = options_.blend_frames;
    ctx.fps = clip.motion.fps;
    Result<ClipConstraints> clip_constraints = ClipConstraints::build(constraints, ctx);
    if (!clip_constraints.ok()) return fail(std::move(clip_constraints).take_status());
    reports.resize(static_cast<size_t>(frames));
    st = for_frame_blocks(frames, grain, [&](FrameRange r) {
      return refine_clip(target, *clip_constraints, options_.solver, r, out.motion,
                         std::span<SolveReport>(reports));
    });
    if (!st.ok()) return fail(std::move(st));
    out.seconds.solve = seconds_since(t0);

    t0 = Clock::now();
    Result<Poses> refined = parallel_poses(target, out.motion, grain, /*with_rotations=*/false);
    if (!refined.ok()) return fail(std::move(refined).take_status());
    ConstraintMetricsInput in;
    in.target = &target;
    in.constraints = &*clip_constraints;
    in.transfer_poses = &*unconstrained;
    in.refined_poses = &*refined;
    in.reports = reports;
    Result<ConstraintMetrics> cm = measure_constraints(in);
    if (!cm.ok()) return fail(std::move(cm).take_status());
    add_constraint_metrics(*cm, out.metrics);
    add_constraint_summaries(target, *clip_constraints, *refined, out.constraints);
    std::vector<float> iterations(static_cast<size_t>(frames));
    for (size_t f = 0; f < iterations.size(); ++f) iterations[f] = static_cast<float>(reports[f].iterations);
    out.metric_series.emplace_back("solver_iterations", std::move(iterations));
    final_poses = std::move(refined).value();
    out.seconds.metrics += seconds_since(t0);
  } else {
    final_poses = std::move(unconstrained).value();
  }

  t0 = Clock::now();
  const RetargetMetrics rm = measure_retarget(plan, *reference_poses, out.motion, final_poses, ground);
  out.metrics.emplace_back("max_bone_length_error", rm.max_bone_length_error);
  out.metrics.emplace_back("mean_direction_error_deg", rm.mean_direction_error_deg);
  out.metrics.emplace_back("max_direction_error_deg", rm.max_direction_error_deg);
  out.metrics.emplace_back("root_height_ratio", rm.root_height_ratio);
  out.metrics.emplace_back("leg_ratio", plan.leg_ratio);
  out.metrics.emplace_back("stride_ratio", plan.stride_ratio);
  out.metrics.emplace_back("constraints", static_cast<double>(constraints.size()));
  out.metric_series.emplace_back("max_direction_error_deg",
                                 std::vector<float>(rm.max_direction_error_deg_per_frame.begin(),
                                                    rm.max_direction_error_deg_per_frame.end()));
  if (options_.positions) out.positions = std::move(final_poses.positions);
  out.seconds.metrics += seconds_since(t0);
  return out;
}

}  // namespace motionmill
