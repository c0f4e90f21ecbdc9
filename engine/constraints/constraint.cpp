#include "engine/constraints/constraint.h"

#include <cmath>

#include "engine/skeleton/skeleton.h"

namespace motionmill {

const char* constraint_type_name(ConstraintType type) {
  switch (type) {
    case ConstraintType::kTouch: return "touch";
    case ConstraintType::kPin: return "pin";
    case ConstraintType::kPlant: return "plant";
    case ConstraintType::kFloor: return "floor";
  }
  return "unknown";
}

std::optional<ConstraintType> constraint_type_from_name(const std::string& name) {
  for (ConstraintType t : {ConstraintType::kTouch, ConstraintType::kPin, ConstraintType::kPlant,
                           ConstraintType::kFloor}) {
    if (name == constraint_type_name(t)) return t;
  }
  return std::nullopt;
}

std::string describe_constraint(const Constraint& c, const Skeleton& target) {
  std::string s = constraint_type_name(c.type);
  s += ' ';
  for (size_t i = 0; i < c.joints.size(); ++i) {
    if (i > 0) s += '+';
    const JointIndex j = c.joints[i];
    s += (j >= 0 && j < target.num_joints()) ? target.joint_name(j) : "#" + std::to_string(j);
  }
  s += " frames [" + std::to_string(c.first) + ", " + std::to_string(c.last) + "]";
  return s;
}

Status validate_constraint(const Constraint& c, int index, const Skeleton& target, long long num_frames) {
  const std::string what = "constraint " + std::to_string(index) + " (" + describe_constraint(c, target) + ")";
  const size_t need = c.type == ConstraintType::kTouch ? 2 : 1;
  if (c.joints.size() != need)
    return error(ErrorCode::kInvalidArgument, what + ": " + constraint_type_name(c.type) + " needs " +
                                                  std::to_string(need) + " joint(s), got " +
                                                  std::to_string(c.joints.size()));
  for (JointIndex j : c.joints) {
    if (j < 0 || j >= target.num_joints())
      return error(ErrorCode::kInvalidArgument, what + ": joint index " + std::to_string(j) +
                                                    " outside the target's " +
                                                    std::to_string(target.num_joints()) + " joints");
  }
  if (need == 2 && c.joints[0] == c.joints[1])
    return error(ErrorCode::kInvalidArgument, what + ": a touch needs two different joints");
  if (c.first < 0 || c.last < c.first || c.last >= num_frames)
    return error(ErrorCode::kInvalidArgument, what + ": frame span must satisfy 0 <= first <= last < " +
                                                  std::to_string(num_frames) + " (the clip's frames)");
  if (!std::isfinite(c.weight) || c.weight < 0)
    return error(ErrorCode::kInvalidArgument, what + ": weight must be finite and >= 0, got " +
                                                  std::to_string(c.weight));
  if (c.distance && (!std::isfinite(*c.distance) || *c.distance < 0))
    return error(ErrorCode::kInvalidArgument, what + ": distance must be finite and >= 0, got " +
                                                  std::to_string(*c.distance));
  if (!c.point.allFinite())
    return error(ErrorCode::kInvalidArgument, what + ": point must be finite");
  return {};
}

}  // namespace motionmill
