#include "engine/math/fast_atan2.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace motionmill {
namespace {

// Distance in units in the last place between two doubles of the same sign (the ordered
// integer representation), huge when the signs differ.
std::int64_t ulp_distance(double a, double b) {
  if (a == b) return 0;  // also +0 == -0 (checked separately where the sign matters)
  if (std::signbit(a) != std::signbit(b)) return std::numeric_limits<std::int64_t>::max();
  const auto ia = std::bit_cast<std::int64_t>(std::fabs(a)), ib = std::bit_cast<std::int64_t>(std::fabs(b));
  return ia > ib ? ia - ib : ib - ia;
}

void expect_close(double y, double x, std::int64_t max_ulp = 2) {
  const double want = std::atan2(y, x), got = fast_atan2(y, x);
  EXPECT_LE(ulp_distance(got, want), max_ulp) << "atan2(" << y << ", " << x << "): got " << got << " want " << want;
  EXPECT_EQ(std::signbit(got), std::signbit(want)) << "atan2(" << y << ", " << x << ")";
}

TEST(FastAtan2, SignedZerosGiveTheExactMultiplesOfPi) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(fast_atan2(0.0, 0.0)), std::bit_cast<std::uint64_t>(0.0));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(fast_atan2(-0.0, 0.0)), std::bit_cast<std::uint64_t>(-0.0));
  EXPECT_EQ(fast_atan2(0.0, -0.0), std::atan2(0.0, -0.0));    // pi
  EXPECT_EQ(fast_atan2(-0.0, -0.0), std::atan2(-0.0, -0.0));  // -pi
  EXPECT_EQ(fast_atan2(0.0, -1.0), std::atan2(0.0, -1.0));
  EXPECT_EQ(fast_atan2(-0.0, -1.0), std::atan2(-0.0, -1.0));
  EXPECT_EQ(fast_atan2(0.0, 3.0), 0.0);
  EXPECT_EQ(fast_atan2(2.0, 0.0), std::atan2(2.0, 0.0));    // pi/2
  EXPECT_EQ(fast_atan2(-2.0, -0.0), std::atan2(-2.0, -0.0));  // -pi/2
}

TEST(FastAtan2, InfinitiesAndNaN) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double y : {inf, -inf, 1.0, -1.0, 0.0, -0.0})
    for (double x : {inf, -inf, 1.0, -1.0, 0.0, -0.0}) expect_close(y, x, 1);
  EXPECT_TRUE(std::isnan(fast_atan2(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(fast_atan2(1.0, std::nan(""))));
  EXPECT_TRUE(std::isnan(fast_atan2(std::nan(""), 0.0)));
  EXPECT_TRUE(std::isnan(fast_atan2(0.0, std::nan(""))));
}

TEST(FastAtan2, TinyAnglesAreTheRatioRoundedOnce) {
  // The metrics' normal case: identity retargets give angles ~1e-15 rad.
  for (double ratio : {1e-300, 1e-200, 1e-30, 1e-17, 1e-15, 3e-13, 1e-9, 1e-5})
    for (double x : {1.0, 0.37, 12.5, -4.0, 1e-3, 1e250}) {
      expect_close(ratio * x, x, 1);
      expect_close(-ratio * x, x, 1);
    }
  expect_close(std::numeric_limits<double>::denorm_min(), 1.0, 0);
  expect_close(std::numeric_limits<double>::min(), 3.0, 1);
}

TEST(FastAtan2, HugeAndMixedMagnitudes) {
  const double big = std::numeric_limits<double>::max();
  for (double y : {big, -big, 1e300, 1e-300, 1.0, -7.0})
    for (double x : {big, -big, 1e300, -1e-300, 1.0, 5e-324}) expect_close(y, x);
}

TEST(FastAtan2, NearTheReductionBoundaries) {
  // q = |y/x| at tan(pi/16), tan(pi/8), tan(3pi/16), 1 and their neighbours, all octants.
  for (double q : {0.19891236737965800691, 0.41421356237309504880, 0.66817863791929891999, 1.0}) {
    double v = q;
    for (int step = 0; step < 4; ++step) v = std::nextafter(v, 0.0);
    for (int step = 0; step < 8; ++step, v = std::nextafter(v, 2.0))
      for (double sy : {1.0, -1.0})
        for (double sx : {1.0, -1.0}) {
          expect_close(sy * v, sx * 1.0);
          expect_close(sx * 1.0, sy * v);
        }
  }
}

TEST(FastAtan2, RandomInputsWithinTwoUlp) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-60, 60);
  std::int64_t worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double y = std::ldexp(uni(rng), i % 2 ? 0 : exponent(rng));
    const double x = std::ldexp(uni(rng), i % 3 ? 0 : exponent(rng));
    const double want = std::atan2(y, x), got = fast_atan2(y, x);
    const std::int64_t d = ulp_distance(got, want);
    worst = std::max(worst, d);
    ASSERT_LE(d, 2) << "atan2(" << y << ", " << x << ")";
  }
  // Per-bone use: y = |cross| >= 0 against any dot product.
  for (int i = 0; i < 100000; ++i) {
    const double y = std::fabs(uni(rng)) * 1e-12, x = uni(rng);
    ASSERT_LE(ulp_distance(fast_atan2(y, x), std::atan2(y, x)), 2) << "atan2(" << y << ", " << x << ")";
  }
  RecordProperty("worst_ulp", static_cast<int>(worst));
}

TEST(FastAtan2, ArrayLoopMatchesScalarCalls) {
  // The vectorised loop (how the metrics call it) gives the same bits as one call each.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  std::vector<double> y(1027), x(1027), out(1027);
  for (size_t i = 0; i < y.size(); ++i) {
    y[i] = uni(rng);
    x[i] = uni(rng);
  }
  for (size_t i = 0; i < y.size(); ++i) out[i] = fast_atan2(y[i], x[i]);
  for (size_t i = 0; i < y.size(); ++i) {
    volatile double yi = y[i], xi = x[i];
    EXPECT_EQ(out[i], fast_atan2(yi, xi));
  }
}

}  // namespace
}  // namespace motionmill
