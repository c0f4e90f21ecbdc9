#include "engine/retarget/plan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

namespace {

Status invalid(std::string msg) { return error(ErrorCode::kInvalidArgument, std::move(msg)); }

Vec3 up_vector(Axis a) { return Vec3::Unit(axis_index(a)); }

// Leg length of a reference whose rest pose is one of its frames and does not stand (a
// clip that starts seated): the pelvis's height above the lowest point in those of up to
// 65 frames spread over the clip that stand, the 90th percentile (a stride's stance leg is
// straight; a jump's pointed toes reach lower), or none when no frame stands. Without it
// both bodies fell back to bone-chain lengths, which count a foot's forward length on some
// rigs and not on others (3% off for H36M onto Mixamo).
std::optional<double> standing_height_over_motion(const Skeleton& reference, const Motion& motion) {
  const auto nj = static_cast<size_t>(reference.num_joints());
  const Vec3 up = up_vector(reference.up_axis());
  std::vector<Quat> global(nj);
  std::vector<Vec3> positions(nj);
  std::vector<double> heights;
  for (const long long f : spread_frames(motion.num_frames(), 65)) {
    forward_kinematics_frame(reference, motion.frame_rotations(f), motion.root_translations[static_cast<size_t>(f)],
                             motion.frame_translations(f), global, positions);
    const Stance stance = measure_stance(reference, positions, global, up);
    if (stance.standing && stance.height > 0.0) heights.push_back(stance.height);
  }
  if (heights.empty()) return std::nullopt;
  const auto q = heights.begin() + static_cast<std::ptrdiff_t>((9 * (heights.size() - 1)) / 10);
  std::nth_element(heights.begin(), q, heights.end());
  return *q;
}

// Bone lengths from `top` down to `bottom`; nullopt when top is not an ancestor of bottom.
std::optional<double> chain_length(const Skeleton& s, JointIndex top, JointIndex bottom) {
  double length = 0;
  for (JointIndex j = bottom; j != top; j = s.parent(j)) {
    if (j == kNoParent) return std::nullopt;
    length += s.offset(j).norm();
  }
  return length;
}

// leg_length of a rest pose that stands: along the skeleton's up axis, or else along the
// axis its rest stands on (guess_up_axis of the rest, pointing the positive way, with the
// head above the pelvis): a Z-up capture whose rest stands along +Y, the root turning it
// upright on every frame (pybvh's 60-joint test file), measured its legs by bone lengths,
// feet and all, 9% over its standing height, and every target sank 25 cm into the floor.
// nullopt when the rest stands along no axis (LAFAN1's lies along +X, head and feet alike).
std::optional<double> standing_rest_leg(const Skeleton& s) {
  if (rest_pose_stands(s)) return leg_length(s);
  const UpAxisGuess rest_up = guess_up_axis(s);
  if (!rest_up.confident || rest_up.sign < 0 || rest_up.axis == s.up_axis()) return std::nullopt;
  SkeletonDesc desc = s.to_desc();
  desc.up_axis = rest_up.axis;
  Result<Skeleton> turned = build_skeleton(desc);
  if (!turned.ok() || !rest_pose_stands(*turned)) return std::nullopt;
  const std::vector<Vec3> rest = turned->rest_positions();
  const int a = axis_index(rest_up.axis);
  double top = -INFINITY;
  for (const Vec3& x : rest) top = std::max(top, x[a]);
  const double pelvis = rest[static_cast<size_t>(pelvis_joint(*turned))][a];
  const double leg = leg_length(*turned);
  if (!(top - pelvis >= 0.25 * leg)) return std::nullopt;
  return leg;
}

}  // namespace

std::optional<ThighShin> thigh_shin_lengths(const Skeleton& reference, const Skeleton& target,
                                            const JointMapping& m) {
  const std::optional<std::array<JointIndex, 2>> legs = leg_branches(target);
  if (!legs || m.reference_of_target.size() != static_cast<size_t>(target.num_joints())) return std::nullopt;
  const std::vector<double> chains = longest_chains(target);
  ThighShin out;
  for (const JointIndex leg : *legs) {
    std::vector<ThighShin> segments;  // top-down along the leg's longest chain
    for (JointIndex j = leg; j != kNoParent; j = longest_child(target, chains, j)) {
      const JointIndex top = m.mapped_ancestor(target, j);
      if (!m.is_mapped(j) || top == kNoParent) continue;
      const std::optional<double> t = chain_length(target, top, j);
      const std::optional<double> r = chain_length(reference, m.reference_of_target[static_cast<size_t>(top)],
                                                   m.reference_of_target[static_cast<size_t>(j)]);
      if (!t || !r) return std::nullopt;
      segments.push_back({*t, *r});
    }
    if (segments.size() < 2) return std::nullopt;
    size_t best = 0;
    for (size_t i = 1; i + 1 < segments.size(); ++i) {
      const auto sum = [&](size_t k) {
        return segments[k].target + segments[k + 1].target + segments[k].reference + segments[k + 1].reference;
      };
      if (sum(i) > sum(best)) best = i;
    }
    out.target += segments[best].target + segments[best + 1].target;
    out.reference += segments[best].reference + segments[best + 1].reference;
  }
  if (!(out.target > 0.0) || !(out.reference > 0.0)) return std::nullopt;
  return out;
}

Result<RetargetPlan> build_plan(const Skeleton& reference, const Skeleton& target, JointMapping mapping,
                                const RetargetOptions& options, const Motion* reference_motion) {
  const int num_ref = reference.num_joints(), num_tgt = target.num_joints();
  if (num_ref == 0) return invalid("reference skeleton \"" + reference.name() + "\" has no joints");
  if (num_tgt == 0) return invalid("target skeleton \"" + target.name() + "\" has no joints");
  if (mapping.reference_of_target.size() != static_cast<size_t>(num_tgt) ||
      mapping.canonical_of_target.size() != static_cast<size_t>(num_tgt))
    return invalid("mapping: sizes " + std::to_string(mapping.reference_of_target.size()) + " / " +
                   std::to_string(mapping.canonical_of_target.size()) + ", need " + std::to_string(num_tgt) +
                   " (target joints)");
  for (JointIndex k = 0; k < num_tgt; ++k) {
    const JointIndex r = mapping.reference_of_target[static_cast<size_t>(k)];
    if (r != kNoParent && (r < 0 || r >= num_ref))
      return invalid("mapping: target joint \"" + target.joint_name(k) + "\" maps to reference joint " +
                     std::to_string(r) + ", reference has " + std::to_string(num_ref) + " joints");
  }
  if (options.root.kind == RootMode::Kind::kAxisScale &&
      !(options.root.axis_scale.allFinite() && (options.root.axis_scale.array() > 0.0).all()))
    return invalid("root translation: axis scale factors must be positive and finite");
  if (reference_motion != nullptr && reference_motion->num_joints != num_ref)
    return invalid("reference motion has " + std::to_string(reference_motion->num_joints) +
                   " joints, reference skeleton \"" + reference.name() + "\" has " + std::to_string(num_ref));

  RetargetPlan plan;
  plan.reference = &reference;
  plan.target = &target;
  plan.mapping = std::move(mapping);
  plan.options = options;
  const JointMapping& m = plan.mapping;
  plan.world_from_reference = rotation_between(up_vector(reference.up_axis()), up_vector(target.up_axis()));
  const Quat& w = plan.world_from_reference;

  // Reference neutral in target world.
  std::vector<Quat> neutral_global(static_cast<size_t>(num_ref), Quat::Identity());
  std::vector<Vec3> neutral_pos = reference.rest_positions();
  if (options.reference_neutral_first_frame) {
    if (reference_motion == nullptr || reference_motion->num_frames() < 1)
      return invalid("reference neutral \"first_frame\" needs a reference motion with at least one frame");
    if (reference_motion->local_rotations.size() != static_cast<size_t>(reference_motion->num_frames() * num_ref))
      return invalid("reference motion: rotations do not match frames x joints");
    MOTIONMILL_RETURN_IF_ERROR(forward_kinematics(reference, *reference_motion, FrameRange{0, 1},
                                                  neutral_global, neutral_pos));
  }
  plan.reference_neutral_global.resize(static_cast<size_t>(num_ref));
  for (size_t r = 0; r < neutral_global.size(); ++r) {
    plan.reference_neutral_global[r] = (w * neutral_global[r]).normalized();
    neutral_pos[r] = w * neutral_pos[r];
  }

  plan.target_mapped_ancestor.resize(static_cast<size_t>(num_tgt));
  for (JointIndex k = 0; k < num_tgt; ++k) plan.target_mapped_ancestor[static_cast<size_t>(k)] = m.mapped_ancestor(target, k);

  // Retarget pose, top-down.
  plan.retarget_pose_global.assign(static_cast<size_t>(num_tgt), Quat::Identity());
  plan.swing_child.assign(static_cast<size_t>(num_tgt), kNoParent);
  plan.swing_bone.assign(static_cast<size_t>(num_tgt), Vec3::Zero());
  if (options.rest_alignment == RestAlignment::kBoneDirection) {
    const std::vector<Vec3> target_rest = target.rest_positions();
    const double tol = 1e-9 * std::max({skeleton_size(target), skeleton_size(reference), 1e-300});
    std::vector<std::vector<JointIndex>> mapped_children(static_cast<size_t>(num_tgt));
    for (JointIndex k = 0; k < num_tgt; ++k) {
      const JointIndex a = plan.target_mapped_ancestor[static_cast<size_t>(k)];
      if (m.is_mapped(k) && a != kNoParent) mapped_children[static_cast<size_t>(a)].push_back(k);
    }
    std::vector<Vec3> from, to;
    std::vector<double> weights;
    for (JointIndex k = 0; k < num_tgt; ++k) {
      const auto ku = static_cast<size_t>(k);
      const JointIndex p = target.parent(k);
      const Quat parent_pose = p == kNoParent ? Quat::Identity() : plan.retarget_pose_global[static_cast<size_t>(p)];
      Quat pose = parent_pose;
      if (m.is_mapped(k)) {
        from.clear();
        to.clear();
        weights.clear();
        const JointIndex rk = m.reference_of_target[ku];
        JointIndex single_child = kNoParent;  // the child of the one-bone case
        for (JointIndex d : mapped_children[ku]) {
          const Vec3 t_bone = target_rest[static_cast<size_t>(d)] - target_rest[ku];
          const Vec3 r_bone = neutral_pos[static_cast<size_t>(m.reference_of_target[static_cast<size_t>(d)])] -
                              neutral_pos[static_cast<size_t>(rk)];
          if (t_bone.norm() <= tol || r_bone.norm() <= tol) continue;
          single_child = d;
          from.push_back(t_bone);
          to.push_back(r_bone);
          weights.push_back(t_bone.norm());
        }
        if (from.size() >= 2) {
          pose = kabsch(from, to, weights, parent_pose);
        } else if (from.size() == 1) {
          pose = rotation_between(parent_pose * from[0], to[0]) * parent_pose;
          // map_joints keeps ref(d) below ref(k) (k is d's nearest mapped ancestor): a
          // parent other than ref(k) means joints in between that the target lacks.
          const JointIndex d = single_child;
          if (reference.parent(m.reference_of_target[static_cast<size_t>(d)]) != rk) {
            plan.swing_child[ku] = d;
            plan.swing_bone[ku] = from[0];
          }
        }
      }
      plan.retarget_pose_global[ku] = pose.normalized();
    }
  }

  plan.target_translated.assign(static_cast<size_t>(num_tgt), 0);
  plan.target_translated[0] = 1;
  for (JointIndex k = 1; k < num_tgt; ++k) {
    const JointIndex r = m.reference_of_target[static_cast<size_t>(k)];
    if (r == kNoParent) continue;
    const bool animated = reference_motion != nullptr &&
                          reference_motion->translation_animated.size() == static_cast<size_t>(num_ref) &&
                          reference_motion->translation_animated[static_cast<size_t>(r)] != 0;
    // The topmost mapped joint below an unmapped (static) target root carries the body's
    // place even when its reference joint is not the reference root: Biped's translation is
    // on "Bip01" above "Bip01 Pelvis", and the mannequin's pelvis mapped to the latter stayed
    // at the origin.
    const bool topmost = plan.target_mapped_ancestor[static_cast<size_t>(k)] == kNoParent;
    if (r == 0 || animated || topmost) plan.target_translated[static_cast<size_t>(k)] = 1;
  }

  if (options.root.kind == RootMode::Kind::kLegRatio) {
    // Each body measured on its own (so that there and back are reciprocal), both the same
    // way: pelvis heights when both rest poses stand, else (a rest pose that lies along +X,
    // as some exporters keep it) the legs' bone lengths.
    // A reference whose rest is one of its frames and does not stand is measured where its
    // motion stands.
    // A rest pose standing along another axis than the motion's up is measured along it.
    const std::optional<double> ref_rest = standing_rest_leg(reference);
    const std::optional<double> posed = options.reference_rest_is_a_frame && reference_motion != nullptr && !ref_rest
                                            ? standing_height_over_motion(reference, *reference_motion)
                                            : std::nullopt;
    const std::optional<double> tgt_rest = standing_rest_leg(target);
    const bool heights = (ref_rest || posed) && tgt_rest;
    const double ref_leg = !heights ? leg_chain_length(reference) : ref_rest ? *ref_rest : *posed;
    const double tgt_leg = heights ? *tgt_rest : leg_chain_length(target);
    if (!(ref_leg > 0.0) || !(tgt_leg > 0.0) || !std::isfinite(ref_leg) || !std::isfinite(tgt_leg))
      return error(ErrorCode::kBadStructure, "root translation \"leg_ratio\": leg length of reference \"" +
                                                 reference.name() + "\" or target \"" + target.name() +
                                                 "\" is zero (use \"copy\" or an axis scale)");
    plan.leg_ratio = tgt_leg / ref_leg;
    const std::optional<ThighShin> strides = thigh_shin_lengths(reference, target, plan.mapping);
    plan.stride_ratio = strides ? strides->target / strides->reference : plan.leg_ratio;
  }
  return plan;
}

std::span<const Quat> target_standing_rotations(const RetargetPlan& plan) {
  if (plan.target == nullptr || rest_pose_stands(*plan.target)) return {};
  const Skeleton& t = *plan.target;
  const auto n = static_cast<size_t>(t.num_joints());
  if (plan.retarget_pose_global.size() != n) return {};
  const std::vector<Vec3> x = positions_of_global_pose(t, plan.retarget_pose_global);
  if (!measure_stance(t, x, plan.retarget_pose_global, up_vector(t.up_axis())).standing) return {};
  return plan.retarget_pose_global;
}

std::vector<std::uint8_t> translated_target_joints(const RetargetPlan& plan, const Motion& reference) {
  std::vector<std::uint8_t> out = plan.target_translated;
  const size_t num_ref = static_cast<size_t>(plan.reference->num_joints());
  if (reference.translation_animated.size() != num_ref) return out;
  for (size_t k = 1; k < out.size(); ++k) {
    const JointIndex r = plan.mapping.reference_of_target[k];
    if (r != kNoParent && reference.translation_animated[static_cast<size_t>(r)] != 0) out[k] = 1;
  }
  return out;
}

Motion make_target_motion(const RetargetPlan& plan, const Motion& reference) {
  const Skeleton& target = *plan.target;
  Motion out = make_rest_motion(target, reference.num_frames(), reference.fps);
  const std::vector<std::uint8_t> translated = translated_target_joints(plan, reference);
  if (std::find(translated.begin() + 1, translated.end(), std::uint8_t{1}) == translated.end()) return out;
  const auto num_joints = static_cast<size_t>(target.num_joints());
  out.translation_animated = translated;
  out.translation_animated[0] = 0;  // the root's translation is root_translations
  out.joint_translations.resize(static_cast<size_t>(reference.num_frames()) * num_joints);
  for (size_t i = 0; i < out.joint_translations.size(); ++i)
    out.joint_translations[i] = target.offset(static_cast<JointIndex>(i % num_joints));
  return out;
}

}  // namespace motionmill
