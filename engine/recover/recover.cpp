#include "engine/recover/recover.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/math/so3.h"

namespace motionmill {

namespace {

Status fail(ErrorCode code, std::string msg, long long frame = -1, std::string joint = {}) {
  ErrorContext ctx;
  ctx.frame = frame;
  ctx.joint = std::move(joint);
  return Status(code, std::move(msg), std::move(ctx));
}

// Largest extent of a point set along any axis: the scale for "zero length".
double extent_of(std::span<const Vec3> pts) {
  if (pts.empty()) return 0.0;
  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).maxCoeff();
}

}  // namespace

Result<RecoveredMotion> recover_rotations(const SkeletonDesc& topology, std::span<const Vec3> positions,
                                          double fps, const RecoverOptions& options) {
  const size_t num_joints = topology.joints.size();
  if (num_joints == 0) return fail(ErrorCode::kBadStructure, "topology has no joints");
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    std::ostringstream msg;
    msg << "frame rate must be positive and finite, got " << fps;
    return fail(ErrorCode::kInvalidArgument, msg.str());
  }
  if (positions.size() % num_joints != 0)
    return fail(ErrorCode::kInvalidArgument,
                "positions: " + std::to_string(positions.size()) + " entries is not a multiple of " +
                    std::to_string(num_joints) + " joints (frame-major [frames x joints])");
  const long long num_frames = static_cast<long long>(positions.size() / num_joints);
  if (!options.neutral_positions.empty() && options.neutral_positions.size() != num_joints)
    return fail(ErrorCode::kInvalidArgument, "neutral_positions: size " +
                                                 std::to_string(options.neutral_positions.size()) +
                                                 ", need " + std::to_string(num_joints) + " (joints)");
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!positions[i].allFinite())
      return fail(ErrorCode::kNumeric, "position is not finite", static_cast<long long>(i / num_joints),
                  topology.joints[i % num_joints].name);
  }
  for (size_t j = 0; j < options.neutral_positions.size(); ++j) {
    if (!options.neutral_positions[j].allFinite())
      return fail(ErrorCode::kNumeric, "neutral position is not finite", -1, topology.joints[j].name);
  }

  // Validate the topology first (names, parent order); offsets are replaced below.
  MOTIONMILL_ASSIGN_OR_RETURN(Skeleton topo, build_skeleton(topology));
  std::span<const Vec3> neutral = options.neutral_positions;
  if (neutral.empty() && num_frames > 0) neutral = positions.first(num_joints);

  RecoveredMotion out;
  std::vector<Vec3> offsets(topo.offsets().begin(), topo.offsets().end());
  std::vector<double> rest_length(num_joints, 0.0);
  std::vector<std::uint8_t> coincident(num_joints, 0);
  if (!neutral.empty()) {
    const double tol = 1e-9 * extent_of(neutral);
    offsets[0] = neutral[0];
    for (JointIndex j = 1; j < topo.num_joints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      const auto pu = static_cast<size_t>(topo.parent(j));
      offsets[ju] = neutral[ju] - neutral[pu];
      rest_length[ju] = offsets[ju].norm();
      if (rest_length[ju] <= tol) {
        if (!options.allow_coincident_joints)
          return fail(ErrorCode::kBadStructure,
                      "zero-length neutral bone: joints \"" + topo.joint_name(topo.parent(j)) + "\" and \"" +
                          topo.joint_name(j) + "\" are at one point in the neutral pose",
                      options.neutral_positions.empty() ? 0 : -1, topo.joint_name(j));
        coincident[ju] = 1;
      }
    }
  }
  out.skeleton = topo.with_offsets(offsets);
  const Skeleton& skel = out.skeleton;
  out.motion = make_rest_motion(skel, num_frames, fps);
  out.bone_length_variation.assign(num_joints, 0.0);

  // Scratch sized once; the frame loop does not allocate.
  size_t max_children = 0;
  for (JointIndex j = 0; j < skel.num_joints(); ++j) max_children = std::max(max_children, skel.children(j).size());
  std::vector<Vec3> from(max_children), to(max_children);
  std::vector<double> weights(max_children);
  std::vector<Quat> global(num_joints);

  for (long long f = 0; f < num_frames; ++f) {
    const std::span<const Vec3> x = positions.subspan(static_cast<size_t>(f) * num_joints, num_joints);
    std::span<Quat> local = out.motion.frame_rotations(f);
    out.motion.root_translations[static_cast<size_t>(f)] = x[0];
    for (JointIndex j = 0; j < skel.num_joints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      const JointIndex p = skel.parent(j);
      const Quat parent_global = p == kNoParent ? Quat::Identity() : global[static_cast<size_t>(p)];
      size_t n = 0;
      for (JointIndex c : skel.children(j)) {
        const auto cu = static_cast<size_t>(c);
        if (coincident[cu]) continue;  // no direction to fit
        from[n] = skel.offset(c);
        to[n] = x[cu] - x[ju];
        weights[n] = rest_length[cu];
        ++n;
      }
      Quat g;
      if (n >= 2) {
        g = kabsch(std::span<const Vec3>(from).first(n), std::span<const Vec3>(to).first(n),
                   std::span<const double>(weights).first(n), parent_global);
      } else if (n == 1) {
        g = rotation_between(parent_global * from[0], to[0]) * parent_global;
      } else {
        g = parent_global;
      }
      g.normalize();
      global[ju] = g;
      local[ju] = canonical((parent_global.conjugate() * g).normalized());
      if (p != kNoParent && rest_length[ju] > 0.0) {
        const double len = (x[ju] - x[static_cast<size_t>(p)]).norm();
        double& var = out.bone_length_variation[ju];
        var = std::max(var, std::abs(len - rest_length[ju]) / rest_length[ju]);
      }
    }
  }
  return out;
}

}  // namespace motionmill
