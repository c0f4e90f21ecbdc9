// The reader's two fast paths, each against its reference:
//   parse_decimal_fast vs std::from_chars, bit for bit (random short decimals, edge cases and
//   every number of every shipped fixture);
//   half_angle_sincos_deg vs long double sinl/cosl (in ulps) and std::sin/std::cos (absolute),
//   and the lane quaternion vs euler_to_quat (engine/math/euler.h).
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

#include "engine/math/euler.h"
#include "io/bvh/detail/bvh_euler.h"
#include "io/bvh/detail/bvh_number.h"
#include "io/common/text_file.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

// Returns "" when the fast path agrees with from_chars on `s` (or declines it), else a message.
std::string check_number(const std::string& s) {
  const char* b = s.data();
  const char* e = b + s.size();
  double fast = 0;
  const char* stop = detail::parse_decimal_fast(b, e, fast);
  if (!stop) return {};
  double ref = 0;
  const auto r = std::from_chars(b, e, ref);
  if (r.ec != std::errc() || r.ptr != stop)
    return "\"" + s + "\": the fast path took what from_chars rejects or stops elsewhere";
  if (std::bit_cast<std::uint64_t>(fast) != std::bit_cast<std::uint64_t>(ref)) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "\"%s\": fast %.17g, from_chars %.17g", s.c_str(), fast, ref);
    return buf;
  }
  return {};
}

TEST(BvhNumberFastPath, EdgeCasesMatchFromCharsBitForBit) {
  const char* const cases[] = {
      "0", "-0", "0.0", "-0.000", ".5", "-.5", "5.", "-5.", "1e5", "1E5", "1e+5", "1e-5", "1.e5", "1e22", "1e-22",
      "9007199254740992", "9007199254740993", "-9007199254740991", "1234567890123456789", "0.1", "0.2", "0.3",
      "-12.345678", "123456.789012", "0.000000000000000000001", "4.9406564584124654e-324", "1.7976931348623157e308",
      "8.98846567431158e307", "0.0000000000000000000000000000000000001", "1e23", "1e-23", "00000000000000000000001.5",
      "1.00000000000000000000", "0.12345678901234567890", "2.2250738585072014e-308", "179.99999999999997",
      "89.999999999999986", "-180", "360", "1e0000", "3.14159265358979323846"};
  for (const char* c : cases) EXPECT_EQ(check_number(c), "") << c;
  // Declined spellings (from_chars or the reader's slow path decides them).
  for (const char* c : {"", "-", ".", "-.", "+1", "--1", "inf", "-inf", "nan", "1e", "1e+", "e5", "1x", "1-", "0x10",
                        "1e12345", "12345678901234567890"}) {
    double v = 0;
    EXPECT_EQ(detail::parse_decimal_fast(c, c + std::strlen(c), v), nullptr) << c;
  }
  // A number ends at whitespace or at the end of the text.
  const std::string row = "-1.25 7\t3e2\n";
  double v = 0;
  const char* p = detail::parse_decimal_fast(row.data(), row.data() + row.size(), v);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(v, -1.25);
  EXPECT_EQ(*p, ' ');
}

TEST(BvhNumberFastPath, MillionsOfRandomShortDecimalsMatchFromChars) {
  std::mt19937_64 rng(7);
  long long taken = 0;
  constexpr int kCount = 2'000'000;
  char buf[64];
  for (int i = 0; i < kCount; ++i) {
    // Integer part of 0..7 digits, fraction of 0..12 digits, sometimes an exponent, sometimes
    // a long mantissa (past the 2^53 / 19-digit limits, so the decline path is exercised too).
    const int int_digits = static_cast<int>(rng() % 8);
    const int frac_digits = static_cast<int>(rng() % (i % 17 == 0 ? 22 : 13));
    int n = 0;
    if (rng() & 1) buf[n++] = '-';
    for (int d = 0; d < int_digits; ++d) buf[n++] = static_cast<char>('0' + rng() % 10);
    if (frac_digits > 0 || int_digits == 0) {
      buf[n++] = '.';
      for (int d = 0; d < std::max(frac_digits, 1); ++d) buf[n++] = static_cast<char>('0' + rng() % 10);
    }
    if (i % 5 == 0) n += std::snprintf(buf + n, sizeof buf - static_cast<size_t>(n), "e%d", static_cast<int>(rng() % 61) - 30);
    const std::string s(buf, static_cast<size_t>(n));
    double v = 0;
    if (detail::parse_decimal_fast(s.data(), s.data() + s.size(), v)) ++taken;
    ASSERT_EQ(check_number(s), "") << "case " << i;
  }
  // Most of them must take the fast path, or this test proves little.
  EXPECT_GT(taken, kCount * 8 / 10);
}

TEST(BvhNumberFastPath, EveryNumberOfEveryFixtureMatchesFromChars) {
  long long numbers = 0, taken = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::data_path("bvh"))) {
    if (entry.path().extension() != ".bvh") continue;
    Result<std::string> text = read_file(entry.path().string());
    ASSERT_TRUE(text.ok()) << text.status().to_string();
    const std::string& t = *text;
    size_t i = 0;
    while (i < t.size()) {
      while (i < t.size() && detail::is_space(t[i])) ++i;
      size_t j = i;
      while (j < t.size() && !detail::is_space(t[j])) ++j;
      if (j > i) {
        const std::string token = t.substr(i, j - i);
        double v = 0;
        if (detail::parse_decimal_fast(token.data(), token.data() + token.size(), v)) ++taken;
        ++numbers;
        ASSERT_EQ(check_number(token), "") << entry.path().filename().string();
      }
      i = j;
    }
  }
  EXPECT_GT(numbers, 500'000);
  EXPECT_GT(taken, numbers * 9 / 10);  // the MOTION rows are nearly all of the tokens
}

// Error of x against the long double reference, in ulps of the reference rounded to double.
double ulps(double x, long double ref) {
  const double r = static_cast<double>(ref);
  if (r == 0) return x == 0 ? 0 : INFINITY;
  const double ulp = std::nextafter(std::abs(r), INFINITY) - std::abs(r);
  return static_cast<double>(std::abs(static_cast<long double>(x) - ref) / ulp);
}

// sin, cos of half of d degrees in long double. The reduction d - 180 k is exact in double
// (see bvh_euler.h); the quadrant is applied by exact swaps and negations.
void reference_half_sincos(double d, long double& out_s, long double& out_c) {
  const double k = std::nearbyint(d / 180.0);
  const long double r = static_cast<long double>(d - 180.0 * k) * (std::numbers::pi_v<long double> / 360.0L);
  const long double s = std::sin(r), c = std::cos(r);
  const long long q = ((static_cast<long long>(k) % 4) + 4) % 4;
  out_s = q == 0 ? s : q == 1 ? c : q == 2 ? -s : -c;
  out_c = q == 0 ? c : q == 1 ? -s : q == 2 ? -c : s;
}

TEST(BvhEulerLanes, HalfAngleSincosIsWithinTwoUlpsOfLongDouble) {
  std::mt19937_64 rng(11);
  std::vector<double> deg;
  for (int i = 0; i < 200'000; ++i) {
    const double scale = i % 4 == 0 ? 1e6 : i % 4 == 1 ? 1e3 : i % 4 == 2 ? 360.0 : 1.0;
    deg.push_back(std::uniform_real_distribution<double>(-scale, scale)(rng));
  }
  for (int k = -4000; k <= 4000; ++k) {  // exact multiples of 45 degrees and their neighbours
    deg.push_back(45.0 * k);
    deg.push_back(std::nextafter(45.0 * k, INFINITY));
    deg.push_back(std::nextafter(45.0 * k, -INFINITY));
  }
  deg.push_back(999999.9999999999);
  deg.push_back(-999999.9999999999);
  std::vector<double> s(deg.size()), c(deg.size());
  detail::half_angle_sincos_deg(deg.data(), s.data(), c.data(), deg.size());
  double worst_s = 0, worst_c = 0;
  for (size_t i = 0; i < deg.size(); ++i) {
    long double rs, rc;
    reference_half_sincos(deg[i], rs, rc);
    // Relative ulps hold even for tiny results: r is rounded relatively, and sin r ~ r.
    const double es = ulps(s[i], rs);
    const double ec = ulps(c[i], rc);
    worst_s = std::max(worst_s, es);
    worst_c = std::max(worst_c, ec);
    ASSERT_LE(es, 2.0) << "sin, deg " << deg[i];
    ASSERT_LE(ec, 2.0) << "cos, deg " << deg[i];
  }
  RecordProperty("max_ulps_sin", std::to_string(worst_s));
  RecordProperty("max_ulps_cos", std::to_string(worst_c));
  std::printf("half-angle sincos: max error %.3f ulp (sin), %.3f ulp (cos) over %zu angles\n", worst_s, worst_c,
              deg.size());
}

TEST(BvhEulerLanes, MatchesLibmAcrossTheWholeRangeAndIsExactAtMultiplesOf180) {
  constexpr double kHalf = std::numbers::pi / 360.0;
  std::mt19937_64 rng(5);
  std::vector<double> deg;
  for (int i = 0; i < 100'000; ++i) deg.push_back(std::uniform_real_distribution<double>(-3e6, 3e6)(rng));
  for (double d : {0.0, -0.0, 1e-300, -1e-300, 999999.0, 1e6, -1e6, 1e7, 1e15, -1e300}) deg.push_back(d);
  std::vector<double> s(deg.size()), c(deg.size());
  detail::half_angle_sincos_deg(deg.data(), s.data(), c.data(), deg.size());
  for (size_t i = 0; i < deg.size(); ++i) {
    // libm's own argument d * pi/360 is rounded: its error grows with |d|.
    const double tol = 1e-16 + 2e-18 * std::abs(deg[i]);
    ASSERT_NEAR(s[i], std::sin(deg[i] * kHalf), tol) << deg[i];
    ASSERT_NEAR(c[i], std::cos(deg[i] * kHalf), tol) << deg[i];
    ASSERT_NEAR(s[i] * s[i] + c[i] * c[i], 1.0, 4e-16) << deg[i];
  }
  // Where the half angle is a multiple of 90 degrees the answer is exact (libm: exact at 0).
  for (int k = -8; k <= 8; ++k) {
    const double d = 180.0 * k;
    double sk, ck;
    detail::half_angle_sincos_deg(&d, &sk, &ck, 1);
    const int q = ((k % 4) + 4) % 4;
    EXPECT_EQ(sk, q == 1 ? 1.0 : q == 3 ? -1.0 : 0.0) << d;
    EXPECT_EQ(ck, q == 0 ? 1.0 : q == 2 ? -1.0 : 0.0) << d;
  }
  double s0, c0;
  const double zero = 0.0;
  detail::half_angle_sincos_deg(&zero, &s0, &c0, 1);
  EXPECT_EQ(s0, std::sin(0.0));
  EXPECT_EQ(c0, std::cos(0.0));
}

TEST(BvhEulerLanes, RowOfJointsMatchesEulerToQuatAndIsUnit) {
  // A "row" of 6 * 50 joints (every order), converted in one call as the reader does.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-720.0, 720.0);
  const EulerOrder orders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                               EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};
  const size_t n = 300;
  std::vector<double> deg(3 * n), s(3 * n), c(3 * n), parity(n), products(4 * n);
  std::vector<EulerAxes> axes(n);
  for (int round = 0; round < 50; ++round) {
    for (size_t j = 0; j < n; ++j) {
      axes[j] = euler_axes(orders[j % 6]);
      parity[j] = detail::axes_parity(axes[j]);
      for (size_t p = 0; p < 3; ++p) deg[p * n + j] = u(rng);
    }
    detail::half_angle_sincos_deg(deg.data(), s.data(), c.data(), 3 * n);
    detail::axis_products(s.data(), c.data(), parity.data(), n, products.data());
    for (size_t j = 0; j < n; ++j) {
      const Quat q = detail::quat_from_products(axes[j], products.data(), n, j);
      const Vec3 rad = Vec3(deg[j], deg[n + j], deg[2 * n + j]) * (std::numbers::pi / 180.0);
      const Quat ref = euler_to_quat(orders[j % 6], rad);
      // Same sign (no flip from the quadrant logic), a few ulps of 1.
      ASSERT_LE((q.coeffs() - ref.coeffs()).cwiseAbs().maxCoeff(), 2e-15) << euler_order_name(orders[j % 6]);
      ASSERT_NEAR(q.squaredNorm(), 1.0, 1e-15);
    }
  }
}

}  // namespace
}  // namespace motionmill::io
