#include "engine/motion/motion.h"

#include <cmath>
#include <sstream>

namespace motionmill {

Motion make_rest_motion(const Skeleton& skeleton, long long num_frames, double fps) {
  Motion m;
  m.fps = fps;
  m.num_joints = skeleton.num_joints();
  m.root_translations.assign(static_cast<size_t>(num_frames),
                             skeleton.num_joints() > 0 ? skeleton.offset(0) : Vec3::Zero());
  m.local_rotations.assign(static_cast<size_t>(num_frames * m.num_joints), Quat::Identity());
  return m;
}

Status validate_motion(const Skeleton& skeleton, const Motion& m) {
  const auto fail = [](std::string msg, long long frame = -1, std::string joint = {}) {
    ErrorContext ctx;
    ctx.frame = frame;
    ctx.joint = std::move(joint);
    return Status(ErrorCode::kNumeric, std::move(msg), std::move(ctx));
  };
  if (m.num_joints != skeleton.num_joints())
    return fail("motion has " + std::to_string(m.num_joints) + " joints, skeleton has " +
                std::to_string(skeleton.num_joints()));
  if (!(m.fps > 0.0) || !std::isfinite(m.fps)) return fail("frame rate must be positive and finite");
  const size_t f = static_cast<size_t>(m.num_frames());
  const size_t j = static_cast<size_t>(m.num_joints);
  if (m.local_rotations.size() != f * j)
    return fail("local_rotations has " + std::to_string(m.local_rotations.size()) + " entries, need " +
                std::to_string(f * j) + " (frames x joints)");
  if (!m.joint_translations.empty() && m.joint_translations.size() != f * j)
    return fail("joint_translations has " + std::to_string(m.joint_translations.size()) +
                " entries, need " + std::to_string(f * j));
  if (!m.translation_animated.empty() && m.translation_animated.size() != j)
    return fail("translation_animated has " + std::to_string(m.translation_animated.size()) +
                " entries, need " + std::to_string(j));
  for (size_t i = 0; i < f; ++i) {
    if (!m.root_translations[i].allFinite())
      return fail("root translation is not finite", static_cast<long long>(i), skeleton.joint_name(0));
  }
  double worst = 0.0;
  size_t worst_index = 0;
  for (size_t i = 0; i < m.local_rotations.size(); ++i) {
    const Quat& q = m.local_rotations[i];
    const double dev = q.coeffs().allFinite() ? std::abs(q.norm() - 1.0) : INFINITY;
    if (dev > worst) {
      worst = dev;
      worst_index = i;
    }
  }
  if (worst > 1e-6) {
    std::ostringstream msg;
    msg << "rotation not unit length (|q| = " << m.local_rotations[worst_index].norm() << ")";
    return fail(msg.str(), static_cast<long long>(worst_index / j),
                skeleton.joint_name(static_cast<JointIndex>(worst_index % j)));
  }
  for (size_t i = 0; i < m.joint_translations.size(); ++i) {
    if (!m.joint_translations[i].allFinite())
      return fail("joint translation is not finite", static_cast<long long>(i / j),
                  skeleton.joint_name(static_cast<JointIndex>(i % j)));
  }
  return {};
}

Motion slice_motion(const Motion& m, FrameRange range) {
  Motion out;
  out.fps = m.fps;
  out.num_joints = m.num_joints;
  out.translation_animated = m.translation_animated;
  const auto b = static_cast<size_t>(range.first), e = static_cast<size_t>(range.end());
  const auto j = static_cast<size_t>(m.num_joints);
  out.root_translations.assign(m.root_translations.begin() + static_cast<long>(b),
                               m.root_translations.begin() + static_cast<long>(e));
  out.local_rotations.assign(m.local_rotations.begin() + static_cast<long>(b * j),
                             m.local_rotations.begin() + static_cast<long>(e * j));
  if (!m.joint_translations.empty())
    out.joint_translations.assign(m.joint_translations.begin() + static_cast<long>(b * j),
                                  m.joint_translations.begin() + static_cast<long>(e * j));
  return out;
}

}  // namespace motionmill
