#include "engine/math/so3.h"

#include <Eigen/SVD>
#include <cassert>
#include <cmath>

namespace motionmill {

Quat so3_exp(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double real, k;  // q = (cos(theta/2), k * w)
  if (theta < 1e-4) {
    // Taylor: cos(t/2) = 1 - t^2/8 + t^4/384, sin(t/2)/t = 1/2 - t^2/48 + t^4/3840.
    real = 1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0;
    k = 0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0;
  } else {
    real = std::cos(0.5 * theta);
    k = std::sin(0.5 * theta) / theta;
  }
  return Quat(real, k * w.x(), k * w.y(), k * w.z());
}

Vec3 so3_log(const Quat& q_in) {
  const Quat q = canonical(q_in);
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-8) {
    // theta ~ 2 s; log ~ 2 v / w (first order) keeps precision for tiny rotations.
    return 2.0 * v / q.w();
  }
  const double theta = 2.0 * std::atan2(s, q.w());
  return v * (theta / s);
}

Quat canonical(const Quat& q) {
  if (q.w() < 0) return Quat(-q.w(), -q.x(), -q.y(), -q.z());
  return q;
}

double rotation_angle(const Quat& q) {
  // atan2 form is accurate near 0 where acos is not.
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

double angle_between(const Quat& a, const Quat& b) { return rotation_angle(a.conjugate() * b); }

SwingTwist swing_twist(const Quat& q, const Vec3& axis) {
  const Vec3 a = axis.normalized();
  const Vec3 projected = a * q.vec().dot(a);
  Quat twist(q.w(), projected.x(), projected.y(), projected.z());
  const double n = twist.norm();
  if (n < 1e-12) {
    twist = Quat::Identity();
  } else {
    twist.coeffs() /= n;
  }
  const Quat swing = q * twist.conjugate();
  return {swing, twist};
}

Quat rotation_between(const Vec3& from, const Vec3& to) {
  const double nf = from.norm(), nt = to.norm();
  if (nf < 1e-300 || nt < 1e-300) return Quat::Identity();
  const Vec3 a = from / nf, b = to / nt;
  const double c = a.dot(b);
  if (c < -1.0 + 1e-12) {
    // Opposite: half turn about any axis orthogonal to a; take the one from the
    // coordinate axis least aligned with a, so the choice is stable.
    Vec3 ortho = std::abs(a.x()) < 0.9 ? Vec3::UnitX().cross(a) : Vec3::UnitY().cross(a);
    ortho.normalize();
    return Quat(0.0, ortho.x(), ortho.y(), ortho.z());
  }
  // Half-way quaternion: q = (1 + c, a x b), normalised. Stable away from c = -1.
  const Vec3 axis = a.cross(b);
  Quat q(1.0 + c, axis.x(), axis.y(), axis.z());
  q.normalize();
  return q;
}

Quat kabsch(std::span<const Vec3> from, std::span<const Vec3> to,
            std::span<const double> weights, const Quat& prior) {
  assert(from.size() == to.size());
  assert(weights.empty() || weights.size() == from.size());
  Mat3 h = Mat3::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    h += w * from[i] * to[i].transpose();
  }
  Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  if (!(sv(0) > 0.0)) return prior;
  if (sv(1) <= 1e-10 * sv(0)) {
    // h = sv(0) u v^T: every optimal R takes u to v, and the rotation about v is free.
    // (The weighted mean direction is no such direction: it vanishes for opposite bones.)
    const Vec3 u = svd.matrixU().col(0), v = svd.matrixV().col(0);
    return (rotation_between(prior * u, v) * prior).normalized();
  }
  const Mat3 u = svd.matrixU(), v = svd.matrixV();
  Mat3 d = Mat3::Identity();
  d(2, 2) = (v * u.transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Mat3 r = v * d * u.transpose();
  Quat q(r);
  q.normalize();
  return q;
}

}  // namespace motionmill
