#include "engine/retarget/transfer.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "engine/math/quat_transpose.h"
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
  // bone_direction reads the reference's rotations from its poses only: they may be gone.
  const bool rotations_read = plan.options.rest_alignment != RestAlignment::kBoneDirection;
  if (reference.local_rotations.size() != need && (rotations_read || !reference.local_rotations.empty()))
    return invalid("reference motion: " + std::to_string(reference.local_rotations.size()) +
                   " rotations, need " + std::to_string(need) + " (frames x joints)");
  if (poses.num_joints != num_ref || poses.positions.size() != need || poses.global_rotations.size() != need)
    return invalid("reference poses: " + std::to_string(poses.positions.size()) + " positions / " +
                   std::to_string(poses.global_rotations.size()) + " rotations of " +
                   std::to_string(poses.num_joints) + " joints, need " + std::to_string(need) +
                   " (compute_poses of the reference motion)");
  return {};
}

// Quaternion components of kLanes frames side by side, so the per-joint math of the
// bone_direction transfer runs on SIMD lanes (GCC vectorises the lane loops at -O3).
constexpr int kLanes = 8;
struct alignas(64) QuatLanes {  // whole cache lines: a 64-byte store or load never splits
  double w[kLanes], x[kLanes], y[kLanes], z[kLanes];
};

// out = a * b on every lane (Hamilton product, Eigen's (w, x, y, z) convention).
inline void mul_lanes(const QuatLanes& a, const QuatLanes& b, QuatLanes& out) {
  for (int l = 0; l < kLanes; ++l) {
    const double w = a.w[l] * b.w[l] - a.x[l] * b.x[l] - a.y[l] * b.y[l] - a.z[l] * b.z[l];
    const double x = a.w[l] * b.x[l] + a.x[l] * b.w[l] + a.y[l] * b.z[l] - a.z[l] * b.y[l];
    const double y = a.w[l] * b.y[l] - a.x[l] * b.z[l] + a.y[l] * b.w[l] + a.z[l] * b.x[l];
    const double z = a.w[l] * b.z[l] + a.x[l] * b.y[l] - a.y[l] * b.x[l] + a.z[l] * b.w[l];
    out.w[l] = w;
    out.x[l] = x;
    out.y[l] = y;
    out.z[l] = z;
  }
}
// out = conj(a) * b on every lane.
inline void conj_mul_lanes(const QuatLanes& a, const QuatLanes& b, QuatLanes& out) {
  for (int l = 0; l < kLanes; ++l) {
    const double w = a.w[l] * b.w[l] + a.x[l] * b.x[l] + a.y[l] * b.y[l] + a.z[l] * b.z[l];
    const double x = a.w[l] * b.x[l] - a.x[l] * b.w[l] - a.y[l] * b.z[l] + a.z[l] * b.y[l];
    const double y = a.w[l] * b.y[l] + a.x[l] * b.z[l] - a.y[l] * b.w[l] - a.z[l] * b.x[l];
    const double z = a.w[l] * b.z[l] - a.x[l] * b.y[l] + a.y[l] * b.x[l] - a.z[l] * b.w[l];
    out.w[l] = w;
    out.x[l] = x;
    out.y[l] = y;
    out.z[l] = z;
  }
}
// q / |q| on every lane, negated where w < 0 (the canonical w >= 0 folded into the scale).
// A function of its own, like the products above: inlined into the joint loop, GCC 12
// took this loop lane by lane (eight scalar sqrt and divisions, an eighth of the stage).
inline void normalise_canonical_lanes(QuatLanes& q) {
#pragma GCC unroll 1
  for (int l = 0; l < kLanes; ++l) {
    const double norm = std::sqrt(q.w[l] * q.w[l] + q.x[l] * q.x[l] + q.y[l] * q.y[l] + q.z[l] * q.z[l]);
    const double scale = (q.w[l] < 0 ? -1.0 : 1.0) / norm;
    q.w[l] *= scale;
    q.x[l] *= scale;
    q.y[l] *= scale;
    q.z[l] *= scale;
  }
}
// Joint j's global rotations of frames f0 .. f0 + 7 into lanes, when all eight exist and
// AVX-512 can move them whole; false otherwise (the caller copies them element-wise).
inline bool gather_lanes(const Poses& poses, long long f0, int n, JointIndex j, QuatLanes& out) {
  if (n != kLanes) return false;
  const Quat* rotations[kLanes];
  for (int l = 0; l < kLanes; ++l) rotations[l] = &poses.global_rotation(f0 + l, j);
  return quats_to_lanes8(rotations, out.x, out.y, out.z, out.w);
}
inline QuatLanes broadcast(const Quat& q) {
  QuatLanes out;
  for (int l = 0; l < kLanes; ++l) {
    out.w[l] = q.w();
    out.x[l] = q.x();
    out.y[l] = q.y();
    out.z[l] = q.z();
  }
  return out;
}

// The chain swing (RetargetPlan::swing_child): g (G^_k, target world) turned by the minimal
// rotation that points its bone (in k's frame) along the posed reference chain.
inline Quat swing_to_chain(const Quat& g, const Vec3& bone, const Vec3& chain) {
  return rotation_between(g * bone, chain) * g;
}
Vec3 reference_chain(const RetargetPlan& plan, const Poses& poses, long long f, size_t k) {
  const JointIndex rk = plan.mapping.reference_of_target[k];
  const JointIndex rd = plan.mapping.reference_of_target[static_cast<size_t>(plan.swing_child[k])];
  return plan.world_from_reference * (poses.position(f, rd) - poses.position(f, rk));
}

// The bone_direction transfer of the rotations of frames [first, end) when no non-root
// target joint is translated: for a mapped joint G_k = w * G_ref(f, r) * tail_k, for an
// unmapped one G_k = G_parent * pose_local_k; stored L_k = canonical(normalise(G_parent^-1 G_k)).
// Each frame is computed from its own inputs only, whichever lane it lands in.
void transfer_rotations_in_lanes(const RetargetPlan& plan, const std::vector<Quat>& align_tail,
                                 const std::vector<Quat>& pose_local, const Poses& reference_poses, long long first,
                                 long long end, std::vector<QuatLanes>& global, Motion& out_target) {
  const Skeleton& tgt = *plan.target;
  const std::vector<JointIndex>& ref_of = plan.mapping.reference_of_target;
  const Quat& w = plan.world_from_reference;
  const int nj = tgt.num_joints();
  const QuatLanes w_lanes = broadcast(w);
  for (long long f0 = first; f0 < end; f0 += kLanes) {
    const int n = static_cast<int>(std::min<long long>(kLanes, end - f0));
    for (JointIndex k = 0; k < nj; ++k) {
      const auto ku = static_cast<size_t>(k);
      const JointIndex p = tgt.parent(k);
      const JointIndex r = ref_of[ku];
      QuatLanes& g = global[ku];
      if (r != kNoParent) {
        QuatLanes ref;
        if (!gather_lanes(reference_poses, f0, n, r, ref)) {
          for (int l = 0; l < kLanes; ++l) {  // lanes past the clip's end repeat its last frame
            const Quat& q = reference_poses.global_rotation(f0 + std::min(l, n - 1), r);
            ref.w[l] = q.w();
            ref.x[l] = q.x();
            ref.y[l] = q.y();
            ref.z[l] = q.z();
          }
        }
        QuatLanes t;
        mul_lanes(ref, broadcast(align_tail[ku]), t);
        mul_lanes(w_lanes, t, g);
        if (plan.swing_child[ku] != kNoParent) {
          for (int l = 0; l < kLanes; ++l) {  // scalar: only the few swung joints come here
            const Quat q = swing_to_chain(Quat(g.w[l], g.x[l], g.y[l], g.z[l]), plan.swing_bone[ku],
                                          reference_chain(plan, reference_poses, f0 + std::min(l, n - 1), ku));
            g.w[l] = q.w();
            g.x[l] = q.x();
            g.y[l] = q.y();
            g.z[l] = q.z();
          }
        }
      } else if (p == kNoParent) {
        g = broadcast(pose_local[ku]);
      } else {
        mul_lanes(global[static_cast<size_t>(p)], broadcast(pose_local[ku]), g);
      }
      QuatLanes local;
      if (p == kNoParent) {
        local = g;
      } else {
        conj_mul_lanes(global[static_cast<size_t>(p)], g, local);
      }
      normalise_canonical_lanes(local);
      if (n == kLanes) {  // by 4x4 transposes: element loads of the lanes just stored stall store forwarding
        for (int l = 0; l < kLanes; l += 4)
          lanes_to_quats(local.x + l, local.y + l, local.z + l, local.w + l, out_target.rotation(f0 + l, k),
                         out_target.rotation(f0 + l + 1, k), out_target.rotation(f0 + l + 2, k),
                         out_target.rotation(f0 + l + 3, k));
      } else {
        for (int l = 0; l < n; ++l) out_target.rotation(f0 + l, k) = Quat(local.w[l], local.x[l], local.y[l], local.z[l]);
      }
    }
  }
}

}  // namespace

void frame_lowest_points(const RetargetPlan& plan, const Poses& poses, FrameRange range, std::span<double> lowest) {
  const Skeleton& ref = *plan.reference;
  const int num_ref = ref.num_joints();
  const int up = axis_index(plan.target->up_axis());
  // Height in the target world = one row of the world-from-reference rotation.
  const Vec3 up_row = plan.world_from_reference.toRotationMatrix().row(up).transpose();
  for (long long f = range.first; f < range.end(); ++f) {
    double lo = INFINITY;
    for (JointIndex j = 0; j < num_ref; ++j) {
      const Vec3& x = poses.position(f, j);
      lo = std::min(lo, up_row.dot(x));
      if (const auto& es = ref.end_site(j)) lo = std::min(lo, up_row.dot(x + poses.global_rotation(f, j) * *es));
    }
    lowest[static_cast<size_t>(f - range.first)] = lo;
  }
}

ClipGround ground_from_lowest(std::vector<double> lowest) {
  ClipGround ground;
  const auto num_frames = static_cast<long long>(lowest.size());
  if (num_frames == 0) return ground;
  // 2nd percentile: a few glitched frames (a foot through the floor) do not move the floor.
  const auto nth = static_cast<size_t>(std::floor(0.02 * static_cast<double>(num_frames - 1)));
  std::nth_element(lowest.begin(), lowest.begin() + static_cast<long>(nth), lowest.end());
  ground.reference_floor = lowest[nth];
  return ground;
}

ClipGround estimate_ground(const RetargetPlan& plan, const Motion& reference, const Poses& poses) {
  const long long num_frames = reference.num_frames();
  const int num_ref = plan.reference->num_joints();
  if (num_frames == 0 || num_ref == 0 || poses.positions.size() < static_cast<size_t>(num_frames * num_ref))
    return {};
  // Each frame's lowest point on its own (in parallel: a serial pass was a fifth of a long
  // clip's transfer stage at 2 threads); the percentile is the same at any thread count.
  std::vector<double> lowest(static_cast<size_t>(num_frames));
  tbb::parallel_for(tbb::blocked_range<long long>(0, num_frames, 4096), [&](const tbb::blocked_range<long long>& r) {
    const FrameRange range{r.begin(), r.end() - r.begin()};
    frame_lowest_points(plan, poses, range, std::span<double>(lowest).subspan(static_cast<size_t>(r.begin())));
  });
  return ground_from_lowest(std::move(lowest));
}

RootMap make_root_map(const RetargetPlan& plan, const ClipGround& ground) {
  RootMap m;
  m.world_from_reference = plan.world_from_reference;
  m.copy = plan.options.root.kind == RootMode::Kind::kCopy;
  const int up = plan.target ? axis_index(plan.target->up_axis()) : 1;
  if (plan.options.root.kind == RootMode::Kind::kLegRatio) {
    m.scale.setConstant(plan.stride_ratio);
    m.scale[up] = plan.leg_ratio;
    m.shape_scale.setConstant(plan.leg_ratio);
  }
  if (plan.options.root.kind == RootMode::Kind::kAxisScale) m.scale = m.shape_scale = plan.options.root.axis_scale;
  m.target_floor = m.copy ? ground.reference_floor : m.scale[up] * ground.reference_floor;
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
      plan.reference_neutral_global.size() != static_cast<size_t>(num_ref) ||
      plan.swing_child.size() != static_cast<size_t>(num_tgt) || plan.swing_bone.size() != static_cast<size_t>(num_tgt))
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
  // [J_target] the nearest translated, mapped proper ancestor of each joint, when the root
  // map is not uniform: a translated joint below one is placed from it by the shape scale.
  std::vector<JointIndex> placed_from(nt, kNoParent);
  if (!root_map.uniform()) {
    for (JointIndex k = 1; k < num_tgt; ++k) {
      const JointIndex p = tgt.parent(k);
      const auto pu = static_cast<size_t>(p);
      placed_from[static_cast<size_t>(k)] =
          translated[pu] && plan.mapping.reference_of_target[pu] != kNoParent ? p : placed_from[pu];
    }
  }
  std::vector<Quat> global(nt);
  std::vector<Vec3> pos(nt);  // world positions, needed only to express translated joints locally
  const std::vector<JointIndex>& ref_of = plan.mapping.reference_of_target;

  if (align && !any_joint_translated) {
    std::vector<QuatLanes> lanes(nt);
    transfer_rotations_in_lanes(plan, align_tail, pose_local, reference_poses, range.first, range.end(), lanes,
                                out_target);
    const JointIndex r0 = ref_of[0];
    for (long long f = range.first; f < range.end(); ++f)
      out_target.root_translations[static_cast<size_t>(f)] =
          r0 != kNoParent ? root_map.apply(reference_poses.position(f, r0)) : tgt.offset(0);
    return {};
  }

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
          if (plan.swing_child[ku] != kNoParent)
            g = swing_to_chain(g, plan.swing_bone[ku], reference_chain(plan, reference_poses, f, ku));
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
        if (r != kNoParent) {
          const JointIndex a = placed_from[ku];
          x = a == kNoParent ? root_map.apply(reference_poses.position(f, r))
                             : Vec3(pos[static_cast<size_t>(a)] +
                                    root_map.apply_shape(reference_poses.position(f, r) -
                                                         reference_poses.position(f, ref_of[static_cast<size_t>(a)])));
        }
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
