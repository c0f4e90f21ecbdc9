#include "engine/retarget/transfer.h"

#include <algorithm>
#include <cmath>

#include "engine/math/so3.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

namespace {

Status invalid(std::string msg) { return error(ErrorCode::kInvalidArgument, std::move(msg)); }

Status check_reference(const RetargetPlan& plan, const Motion& reference, const Poses& poses) {
  if (plan.reference == nullptr || plan.target == nullptr) return invalid("plan: no skeletons (use build_plan)");
  const int num_ref = plan.reference->num_joints();
  const auto need = static_cast<size_t>(reference.num_frames() * num_ref);
  if (reference.num_joints != num_ref)
    return invalid("reference motion has " + std::to_string(reference.num_joints) + " joints, skeleton \"" +
                   plan.reference->name() + "\" has " + std::to_string(num_ref));
  if (reference.local_rotations.size() != need)
    return invalid("reference motion: " + std::to_string(reference.local_rotations.size()) +
                   " rotations, need " + std::to_string(need) + " (frames x joints)");
  if (poses.num_joints != num_ref || poses.positions.size() != need || poses.global_rotations.size() != need)
    return invalid("reference poses: " + std::to_string(poses.positions.size()) + " positions / " +
                   std::to_string(poses.global_rotations.size()) + " rotations of " +
                   std::to_string(poses.num_joints) + " joints, need " + std::to_string(need) +
                   " (compute_poses of the reference motion)");
  return {};
}

}  // namespace

ClipGround estimate_ground(const RetargetPlan& plan, const Motion& reference, const Poses& poses) {
  ClipGround ground;
  const Skeleton& ref = *plan.reference;
  const long long num_frames = reference.num_frames();
  const int num_ref = ref.num_joints();
  if (num_frames == 0 || num_ref == 0 || poses.positions.size() < static_cast<size_t>(num_frames * num_ref))
    return ground;
  const Quat& w = plan.world_from_reference;
  const int up = axis_index(plan.target->up_axis());
  // Height in the target world = one row of the world-from-reference rotation.
  const Vec3 up_row = w.toRotationMatrix().row(up).transpose();
  std::vector<double> lowest(static_cast<size_t>(num_frames));
  for (long long f = 0; f < num_frames; ++f) {
    double lo = INFINITY;
    for (JointIndex j = 0; j < num_ref; ++j) {
      const Vec3& x = poses.position(f, j);
      lo = std::min(lo, up_row.dot(x));
      if (const auto& es = ref.end_site(j)) lo = std::min(lo, up_row.dot(x + poses.global_rotation(f, j) * *es));
    }
    lowest[static_cast<size_t>(f)] = lo;
  }
  // 2nd percentile: a few glitched frames (a foot through the floor) do not move the floor.
  const auto nth = static_cast<size_t>(std::floor(0.02 * static_cast<double>(num_frames - 1)));
  std::nth_element(lowest.begin(), lowest.begin() + static_cast<long>(nth), lowest.end());
  ground.reference_floor = lowest[nth];
  ground.first_root = w * poses.position(0, pelvis_joint(ref));
  return ground;
}

RootMap make_root_map(const RetargetPlan& plan, const ClipGround& ground) {
  RootMap m;
  m.world_from_reference = plan.world_from_reference;
  m.copy = plan.options.root.kind == RootMode::Kind::kCopy;
  if (plan.options.root.kind == RootMode::Kind::kLegRatio) m.scale.setConstant(plan.leg_ratio);
  if (plan.options.root.kind == RootMode::Kind::kAxisScale) m.scale = plan.options.root.axis_scale;
  m.origin = ground.first_root;
  if (plan.target) m.origin[axis_index(plan.target->up_axis())] = ground.reference_floor;
  return m;
}

Status transfer(const RetargetPlan& plan, const Motion& reference, const Poses& reference_poses,
                const ClipGround& ground, FrameRange range, Motion& out_target) {
  MOTIONMILL_RETURN_IF_ERROR(check_reference(plan, reference, reference_poses));
  const Skeleton& tgt = *plan.target;
  const int num_tgt = tgt.num_joints(), num_ref = plan.reference->num_joints();
  const long long num_frames = reference.num_frames();
  if (plan.mapping.reference_of_target.size() != static_cast<size_t>(num_tgt) ||
      plan.retarget_pose_global.size() != static_cast<size_t>(num_tgt) ||
      plan.target_translated.size() != static_cast<size_t>(num_tgt) ||
      plan.reference_neutral_global.size() != static_cast<size_t>(num_ref))
    return invalid("plan: sizes do not match its skeletons (use build_plan)");
  if (out_target.num_joints != num_tgt || out_target.num_frames() != num_frames ||
      out_target.local_rotations.size() != static_cast<size_t>(num_frames * num_tgt))
    return invalid("out_target: " + std::to_string(out_target.num_frames()) + " frames of " +
                   std::to_string(out_target.num_joints) + " joints, need " + std::to_string(num_frames) + " of " +
                   std::to_string(num_tgt) + " (make_target_motion)");
  if (range.first < 0 || range.count < 0 || range.end() > num_frames)
    return invalid("frame range [" + std::to_string(range.first) + ", " + std::to_string(range.end()) +
                   ") outside the clip's " + std::to_string(num_frames) + " frames");

  // Per-call scratch; nothing below allocates per frame.
  const std::vector<std::uint8_t> translated = translated_target_joints(plan, reference);
  const bool any_joint_translated =
      std::find(translated.begin() + 1, translated.end(), std::uint8_t{1}) != translated.end();
  if (any_joint_translated && out_target.joint_translations.size() != static_cast<size_t>(num_frames * num_tgt))
    return invalid("out_target: a non-root target joint is translated but joint_translations has " +
                   std::to_string(out_target.joint_translations.size()) + " entries, need " +
                   std::to_string(num_frames * num_tgt) + " (make_target_motion)");
  const auto nt = static_cast<size_t>(num_tgt);
  const bool align = plan.options.rest_alignment == RestAlignment::kBoneDirection;
  const Quat w = plan.world_from_reference;
  std::vector<Quat> neutral_inverse(static_cast<size_t>(num_ref));
  for (size_t r = 0; r < neutral_inverse.size(); ++r) neutral_inverse[r] = plan.reference_neutral_global[r].conjugate();
  std::vector<Quat> pose_local(nt);
  for (JointIndex k = 0; k < num_tgt; ++k) {
    const JointIndex p = tgt.parent(k);
    const Quat& pk = plan.retarget_pose_global[static_cast<size_t>(k)];
    pose_local[static_cast<size_t>(k)] = p == kNoParent ? pk : plan.retarget_pose_global[static_cast<size_t>(p)].conjugate() * pk;
  }
  // With bone_direction alignment a mapped joint's world rotation is
  // w * G_ref(f, r) * (N_r^-1 * P_k): the bracket is per joint, fixed for the clip.
  std::vector<Quat> align_tail(nt, Quat::Identity());
  for (size_t k = 0; k < nt; ++k) {
    const JointIndex r = plan.mapping.reference_of_target[k];
    if (r != kNoParent) align_tail[k] = neutral_inverse[static_cast<size_t>(r)] * plan.retarget_pose_global[k];
  }
  const RootMap root_map = make_root_map(plan, ground);
  std::vector<Quat> global(nt);
  std::vector<Vec3> pos(nt);  // world positions, needed only to express translated joints locally
  const std::vector<JointIndex>& ref_of = plan.mapping.reference_of_target;

  for (long long f = range.first; f < range.end(); ++f) {
    std::span<Quat> out_local = out_target.frame_rotations(f);
    for (JointIndex k = 0; k < num_tgt; ++k) {
      const auto ku = static_cast<size_t>(k);
      const JointIndex p = tgt.parent(k);
      const JointIndex r = ref_of[ku];
      Quat g, local;
      if (align) {
        if (r != kNoParent) {
          g = w * (reference_poses.global_rotation(f, r) * align_tail[ku]);
        } else {
          g = p == kNoParent ? pose_local[ku] : global[static_cast<size_t>(p)] * pose_local[ku];
        }
        // g is a product of unit quaternions (norm 1 within a few ulps); only the stored
        // local rotation is renormalised, which keeps one sqrt off the parent-to-child chain.
        local = p == kNoParent ? g : global[static_cast<size_t>(p)].conjugate() * g;
      } else {
        local = r != kNoParent ? reference.rotation(f, r) : Quat::Identity();
        if (p == kNoParent) local = w * local;
        g = p == kNoParent ? local : global[static_cast<size_t>(p)] * local;
        g.normalize();
      }
      global[ku] = g;
      out_local[ku] = canonical(local.normalized());

      if (translated[ku]) {
        Vec3 x = tgt.offset(k);  // an unmapped root stays at its rest position
        if (r != kNoParent) x = root_map.apply(reference_poses.position(f, r));
        pos[ku] = x;
        if (p == kNoParent) {
          out_target.root_translations[static_cast<size_t>(f)] = x;
        } else {
          const auto pu = static_cast<size_t>(p);
          out_target.joint_translations[static_cast<size_t>(f) * nt + ku] = global[pu].conjugate() * (x - pos[pu]);
        }
      } else if (any_joint_translated) {
        // Only the root is ever "not translated" with no parent, and the root is always translated.
        const auto pu = static_cast<size_t>(p);
        pos[ku] = pos[pu] + global[pu] * tgt.offset(k);
        out_target.joint_translations[static_cast<size_t>(f) * nt + ku] = tgt.offset(k);
      }
    }
  }
  return {};
}

}  // namespace motionmill
