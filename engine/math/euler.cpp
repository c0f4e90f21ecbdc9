#include "engine/math/euler.h"

#include <algorithm>
#include <cmath>

namespace motionmill {

EulerAxes euler_axes(EulerOrder order) {
  switch (order) {
    case EulerOrder::kXYZ: return {0, 1, 2};
    case EulerOrder::kXZY: return {0, 2, 1};
    case EulerOrder::kYXZ: return {1, 0, 2};
    case EulerOrder::kYZX: return {1, 2, 0};
    case EulerOrder::kZXY: return {2, 0, 1};
    case EulerOrder::kZYX: return {2, 1, 0};
  }
  return {0, 1, 2};
}

const char* euler_order_name(EulerOrder order) {
  switch (order) {
    case EulerOrder::kXYZ: return "XYZ";
    case EulerOrder::kXZY: return "XZY";
    case EulerOrder::kYXZ: return "YXZ";
    case EulerOrder::kYZX: return "YZX";
    case EulerOrder::kZXY: return "ZXY";
    case EulerOrder::kZYX: return "ZYX";
  }
  return "?";
}

std::optional<EulerOrder> euler_order_from_axes(int a, int b, int c) {
  for (EulerOrder o : {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ, EulerOrder::kYZX,
                       EulerOrder::kZXY, EulerOrder::kZYX}) {
    const EulerAxes e = euler_axes(o);
    if (e.first == a && e.second == b && e.third == c) return o;
  }
  return std::nullopt;
}

std::optional<EulerOrder> euler_order_from_string(std::string_view name) {
  if (name.size() != 3) return std::nullopt;
  int axes[3];
  for (int i = 0; i < 3; ++i) {
    const char ch = name[static_cast<size_t>(i)];
    if (ch == 'X' || ch == 'x') axes[i] = 0;
    else if (ch == 'Y' || ch == 'y') axes[i] = 1;
    else if (ch == 'Z' || ch == 'z') axes[i] = 2;
    else return std::nullopt;
  }
  return euler_order_from_axes(axes[0], axes[1], axes[2]);
}

namespace {
Quat axis_rotation(int axis, double angle) {
  const double h = 0.5 * angle;
  const double s = std::sin(h);
  Quat q(std::cos(h), 0, 0, 0);
  q.coeffs()[axis] = s;  // coeffs() is x, y, z, w
  return q;
}
}  // namespace

Quat euler_to_quat(EulerOrder order, const Vec3& a) {
  const EulerAxes e = euler_axes(order);
  return axis_rotation(e.first, a[0]) * axis_rotation(e.second, a[1]) *
         axis_rotation(e.third, a[2]);
}

Vec3 quat_to_euler(EulerOrder order, const Quat& q) {
  const EulerAxes e = euler_axes(order);
  const int i = e.first, j = e.second, k = e.third;
  // +1 for cyclic orders (XYZ, YZX, ZXY), -1 otherwise.
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const Mat3 r = q.normalized().toRotationMatrix();
  const double sin_b = std::clamp(s * r(i, k), -1.0, 1.0);
  const double b = std::asin(sin_b);
  double a, c;
  if (std::abs(sin_b) < 1.0 - 1e-12) {
    a = std::atan2(-s * r(j, k), r(k, k));
    c = std::atan2(-s * r(i, j), r(i, i));
  } else {
    // Gimbal lock: only a +- c is defined; put it all in a.
    a = std::atan2(s * r(k, j), r(j, j));
    c = 0.0;
  }
  return Vec3(a, b, c);
}

}  // namespace motionmill
