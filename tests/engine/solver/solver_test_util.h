#pragma once
// Helpers shared by the solver tests: hand-built arms and one-frame problems.

#include <vector>

#include "engine/constraints/frame_term.h"
#include "engine/kinematics/fk.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill::test {

// A chain along +x: joint 0 at the origin, then `lengths.size()` bones.
inline Skeleton make_chain(const std::vector<double>& lengths) {
  SkeletonDesc d;
  d.joints.push_back({"j0", "", Vec3::Zero(), {}});
  for (size_t i = 0; i < lengths.size(); ++i)
    d.joints.push_back({"j" + std::to_string(i + 1), "j" + std::to_string(i), Vec3(lengths[i], 0, 0), {}});
  return std::move(build_skeleton(d)).value();
}

inline FrameTerm point_term(JointIndex joint, const Vec3& target, double weight = 1.0) {
  FrameTerm t;
  t.kind = TermKind::kPoint;
  t.type = ConstraintType::kPin;
  t.joint = joint;
  t.target = target;
  t.weight = weight;
  return t;
}

inline FrameTerm above_term(JointIndex joint, const Vec3& normal, double level, double weight = 1.0) {
  FrameTerm t;
  t.kind = TermKind::kAbove;
  t.type = ConstraintType::kFloor;
  t.joint = joint;
  t.normal = normal;
  t.level = level;
  t.weight = weight;
  return t;
}

inline std::vector<Vec3> positions_of(const Skeleton& s, const std::vector<Quat>& rot, const Vec3& root) {
  std::vector<Quat> g(rot.size());
  std::vector<Vec3> p(rot.size());
  forward_kinematics_frame(s, rot, root, {}, g, p);
  return p;
}

}  // namespace motionmill::test
