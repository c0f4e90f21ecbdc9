#include "engine/motion/world_turn.h"

#include "engine/math/so3.h"

namespace motionmill {

Quat half_turn_after(Axis up) {
  const int about = (axis_index(up) + 1) % 3;
  return Quat(Eigen::AngleAxisd(M_PI, Vec3::Unit(about)));
}

Result<Skeleton> turn_skeleton(const Skeleton& skeleton, const Quat& turn) {
  SkeletonDesc desc = skeleton.to_desc();
  for (JointDesc& j : desc.joints) {
    j.offset = turn * j.offset;
    if (j.end_site) j.end_site = turn * *j.end_site;
  }
  return build_skeleton(desc);
}

void turn_motion(Motion& motion, const Quat& turn) {
  const Quat inverse = turn.conjugate();
  for (Vec3& t : motion.root_translations) t = turn * t;
  for (Vec3& t : motion.joint_translations) t = turn * t;
  for (Quat& q : motion.local_rotations) q = canonical((turn * q * inverse).normalized());
}

}  // namespace motionmill
