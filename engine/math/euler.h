#pragma once
// Euler angles <-> quaternions for the six intrinsic Tait-Bryan orders.
// Order "ZYX" means R = Rz(a0) * Ry(a1) * Rx(a2), the angles given in the declared order
// (BVH: "CHANNELS 3 Zrotation Yrotation Xrotation" with values a0 a1 a2). Radians.

#include <optional>
#include <string_view>

#include "engine/core/types.h"

namespace motionmill {

enum class EulerOrder : std::uint8_t { kXYZ, kXZY, kYXZ, kYZX, kZXY, kZYX };

// The three axis indices of an order, first to last (e.g. kZYX -> {2, 1, 0}).
struct EulerAxes {
  int first, second, third;
};
EulerAxes euler_axes(EulerOrder order);

// "XYZ" etc.; nullopt for anything else.
std::optional<EulerOrder> euler_order_from_string(std::string_view name);
const char* euler_order_name(EulerOrder order);
// The order whose axes are (a, b, c); nullopt when they are not a permutation of 0,1,2.
std::optional<EulerOrder> euler_order_from_axes(int a, int b, int c);

Quat euler_to_quat(EulerOrder order, const Vec3& angles_rad);

// Angles in declared order with the middle angle in [-pi/2, pi/2]. At gimbal lock the
// third angle is 0. euler_to_quat(order, quat_to_euler(order, q)) == +-q.
Vec3 quat_to_euler(EulerOrder order, const Quat& q);

}  // namespace motionmill
