#pragma once
// SO(3) helpers on Eigen quaternions (convention in engine/core/types.h: Hamilton, unit,
// archive layout w,x,y,z). Rotation vectors are axis * angle in radians.

#include <span>

#include "engine/core/types.h"

namespace motionmill {

// [v]_x: the matrix with skew(v) * u == v.cross(u). Inline: the solver's inner loops use it.
inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// exp: rotation vector -> unit quaternion. Exact for every input; uses a Taylor series
// near zero so that tiny steps keep full precision.
Quat so3_exp(const Vec3& rotation_vector);

// log: unit quaternion -> rotation vector with angle in [0, pi]. q and -q give the same
// result (the shorter rotation).
Vec3 so3_log(const Quat& q);

// q with w >= 0 (the same rotation; one representative for output and comparison).
Quat canonical(const Quat& q);

// Angle in radians of the rotation q, in [0, pi]; sign-aware (q ~ -q).
double rotation_angle(const Quat& q);

// Angle in radians of the rotation a^-1 * b, in [0, pi]; sign-aware (a ~ -a).
double angle_between(const Quat& a, const Quat& b);

// Swing-twist decomposition about a unit `axis`: q = swing * twist, where twist rotates
// about `axis` and swing rotates `axis` along the shortest arc. When q turns `axis` by
// exactly pi the twist is defined as identity.
struct SwingTwist {
  Quat swing;
  Quat twist;
};
SwingTwist swing_twist(const Quat& q, const Vec3& axis);

// The minimal rotation taking direction `from` to direction `to` (neither needs unit
// length). Opposite vectors: a half turn about an axis orthogonal to `from`. A zero
// vector gives identity.
Quat rotation_between(const Vec3& from, const Vec3& to);

// Weighted Kabsch: the rotation R (det +1) minimising sum_i w_i |R from_i - to_i|^2.
// Vectors are not centred (they are bone vectors from one joint). With fewer than two
// independent directions (one bone, collinear bones, or two opposite ones as a pelvis's
// hips) only one direction is determined: the result is then the minimal rotation from
// `prior` (the parent's, for a skeleton) that takes that direction where it goes, so
// nothing about the free axis is invented. All vectors zero: `prior`.
// Sizes must match; weights may be empty (all 1).
Quat kabsch(std::span<const Vec3> from, std::span<const Vec3> to,
            std::span<const double> weights = {}, const Quat& prior = Quat::Identity());

}  // namespace motionmill
