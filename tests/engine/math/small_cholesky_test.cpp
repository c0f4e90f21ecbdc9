// The limb start's small SPD solves: residuals and the factor on random well- and
// ill-conditioned systems, and the cases it must refuse (the caller damps more or gives up).

#include "engine/math/small_cholesky.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace motionmill {
namespace {

// m m^T / N + smallest I with m's last column zero: eigenvalues from `smallest` (exactly,
// once) to a few units.
template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937& rng, double smallest) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, N, N> m = Eigen::Matrix<double, N, N>::Zero();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j + 1 < N; ++j) m(i, j) = normal(rng);
  return m * m.transpose() / N + smallest * Eigen::Matrix<double, N, N>::Identity();
}

// Cholesky is backward stable: the residual of the solve is at rounding level relative to
// |a| |x| whatever the conditioning (a wrong substitution leaves it at order |b|).
template <int N>
void expect_solves(double smallest_eigenvalue) {
  std::mt19937 rng(7 + N);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix<double, N, N> a = random_spd<N>(rng, smallest_eigenvalue);
    a = 0.5 * (a + a.transpose()).eval();
    Eigen::Matrix<double, N, 1> b;
    for (int i = 0; i < N; ++i) b[i] = normal(rng);
    Eigen::Matrix<double, N, N> l;
    ASSERT_TRUE(cholesky_factor(a, l)) << trial;
    for (int i = 0; i < N; ++i) EXPECT_GT(l(i, i), 0.0);
    const Eigen::Matrix<double, N, 1> x = cholesky_solve(l, b);
    EXPECT_LE((a * x - b).norm(), 1e-13 * a.norm() * x.norm()) << trial;
    // The factor itself (its diagonal stored as reciprocals): L L^T = a.
    Eigen::Matrix<double, N, N> lower = l.template triangularView<Eigen::StrictlyLower>();
    for (int i = 0; i < N; ++i) lower(i, i) = 1.0 / l(i, i);
    EXPECT_LE((lower * lower.transpose() - a).norm(), 1e-13 * a.norm()) << trial;
  }
}

TEST(SmallCholesky, SolvesSymmetricPositiveDefiniteSystems) {
  expect_solves<4>(0.5);
  expect_solves<6>(0.5);
  expect_solves<6>(1e-9);  // condition ~1e9, as the multiplier system with its redundant row damped
}

TEST(SmallCholesky, RefusesWhatIsNotPositiveDefinite) {
  Eigen::Matrix4d l;
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a(2, 2) = -1e-3;  // indefinite
  EXPECT_FALSE(cholesky_factor(a, l));
  a(2, 2) = 0;  // singular
  EXPECT_FALSE(cholesky_factor(a, l));
  a = Eigen::Matrix4d::Identity();
  a(1, 0) = a(0, 1) = 2.0;  // symmetric, eigenvalues 3 and -1
  EXPECT_FALSE(cholesky_factor(a, l));
  a = Eigen::Matrix4d::Identity();
  a(3, 1) = a(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cholesky_factor(a, l));
  a = Eigen::Matrix4d::Identity();
  a(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(cholesky_factor(a, l));
}

}  // namespace
}  // namespace motionmill
