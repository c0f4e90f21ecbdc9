#include "engine/math/euler.h"

#include <gtest/gtest.h>

#include <numbers>

#include "tests/common/test_util.h"

namespace motionmill {
namespace {

constexpr EulerOrder kAllOrders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                                     EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};

Mat3 axis_matrix(int axis, double a) {
  Vec3 u = Vec3::Zero();
  u[axis] = 1;
  return Eigen::AngleAxisd(a, u).toRotationMatrix();
}

TEST(Euler, IntrinsicOrderComposesLeftToRight) {
  // ZYX with angles (a, b, c) is Rz(a) * Ry(b) * Rx(c), for every order.
  const Vec3 angles(0.3, -0.7, 1.1);
  for (EulerOrder o : kAllOrders) {
    const EulerAxes e = euler_axes(o);
    const Mat3 expected = axis_matrix(e.first, angles[0]) * axis_matrix(e.second, angles[1]) *
                          axis_matrix(e.third, angles[2]);
    EXPECT_LE((euler_to_quat(o, angles).toRotationMatrix() - expected).norm(), 1e-14)
        << euler_order_name(o);
  }
}

TEST(Euler, RoundTripForAllSixOrders) {
  std::mt19937_64 rng(21);
  for (EulerOrder o : kAllOrders) {
    for (int i = 0; i < 500; ++i) {
      const Quat q = test::random_quat(rng);
      const Vec3 a = quat_to_euler(o, q);
      EXPECT_TRUE(test::quat_near(euler_to_quat(o, a), q, 1e-10))
          << euler_order_name(o) << " seed 21 i " << i;
      EXPECT_LE(std::abs(a[1]), std::numbers::pi / 2 + 1e-12);
    }
  }
}

TEST(Euler, RoundTripAtGimbalLock) {
  for (EulerOrder o : kAllOrders) {
    for (double b : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
      const Quat q = euler_to_quat(o, Vec3(0.4, b, -0.3));
      EXPECT_TRUE(test::quat_near(euler_to_quat(o, quat_to_euler(o, q)), q, 1e-7)) << euler_order_name(o);
    }
  }
}

TEST(Euler, ParsesOrderNames) {
  EXPECT_EQ(euler_order_from_string("ZXY"), EulerOrder::kZXY);
  EXPECT_EQ(euler_order_from_string("xzy"), EulerOrder::kXZY);
  EXPECT_FALSE(euler_order_from_string("XXY").has_value());
  EXPECT_FALSE(euler_order_from_string("XY").has_value());
  for (EulerOrder o : kAllOrders) EXPECT_EQ(euler_order_from_string(euler_order_name(o)), o);
}

}  // namespace
}  // namespace motionmill
