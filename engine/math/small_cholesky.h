#pragma once
// Cholesky factor and solve of small fixed-size symmetric positive definite systems, as
// plain loops the compiler unrolls: the limb start solves a 4 x 4 Newton system and a 6 x 6
// multiplier system a few times per constrained frame. Eigen's LDLT took them through its
// dynamic-size block code with pivoting (perf of BM_RefineClipFeet: ~12% of the solve).

#include <Eigen/Core>

#include <cmath>

namespace motionmill {

// a = L L^T with L lower triangular: `l` gets L's strict lower triangle and, on its
// diagonal, the reciprocals of L's diagonal (the substitutions then multiply: no division
// on their dependency chains). Only a's lower triangle is read; l's upper triangle is left
// as it was. False when a is not positive definite: a pivot <= 0 or not finite.
template <int N>
bool cholesky_factor(const Eigen::Matrix<double, N, N>& a, Eigen::Matrix<double, N, N>& l) {
  for (int j = 0; j < N; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    if (!(d > 0) || !std::isfinite(d)) return false;
    const double inverse = 1.0 / std::sqrt(d);
    l(j, j) = inverse;
    for (int i = j + 1; i < N; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l(i, k) * l(j, k);
      l(i, j) = s * inverse;
    }
  }
  return true;
}

// x with a x = b, from cholesky_factor's l: forward then back substitution.
template <int N>
Eigen::Matrix<double, N, 1> cholesky_solve(const Eigen::Matrix<double, N, N>& l, const Eigen::Matrix<double, N, 1>& b) {
  Eigen::Matrix<double, N, 1> x;
  for (int i = 0; i < N; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= l(i, k) * x[k];
    x[i] = s * l(i, i);
  }
  for (int i = N - 1; i >= 0; --i) {
    double s = x[i];
    for (int k = i + 1; k < N; ++k) s -= l(k, i) * x[k];
    x[i] = s * l(i, i);
  }
  return x;
}

}  // namespace motionmill
