#pragma once
// Small vocabulary types shared by every engine module.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "engine/core/detail/quat_product_avx.h"

namespace motionmill {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
// Unit quaternion, Hamilton product. Eigen stores (x, y, z, w) in memory but its
// constructor takes (w, x, y, z). Everything motionmill writes (archives, reports) uses
// the layout w, x, y, z (DESIGN §7 quaternion_layout="wxyz").
using Quat = Eigen::Quaterniond;

using JointIndex = int;
inline constexpr JointIndex kNoParent = -1;

// Axis indices: 0 = x, 1 = y, 2 = z.
enum class Axis : std::uint8_t { kX = 0, kY = 1, kZ = 2 };
inline int axis_index(Axis a) { return static_cast<int>(a); }

// A half-open range of frames [first, first + count).
struct FrameRange {
  long long first = 0;
  long long count = 0;
  long long end() const { return first + count; }
};

}  // namespace motionmill
