// LargeVector: big buffers come from their own mapping, small ones from operator new; both
// behave as std::vector (contents survive growth and shrinking, alignment of the element
// type, copies and moves), whichever side of the 1 MiB threshold a resize crosses.

#include "engine/core/large_array.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <algorithm>
#include <memory>
#include <numeric>

#include "engine/core/types.h"

namespace motionmill {
namespace {

TEST(LargeVector, KeepsContentsAcrossTheMappingThreshold) {
  LargeVector<std::int64_t> v(1000);
  std::iota(v.begin(), v.end(), 0);
  // 1000 -> 1M elements (8 MB: own mapping) -> back below the threshold.
  v.resize(1 << 20);
  for (size_t i = 0; i < 1000; ++i) ASSERT_EQ(v[i], static_cast<std::int64_t>(i));
  std::iota(v.begin(), v.end(), 0);
  LargeVector<std::int64_t> copy = v;
  v.resize(10);
  v.shrink_to_fit();
  for (size_t i = 0; i < 10; ++i) ASSERT_EQ(v[i], static_cast<std::int64_t>(i));
  ASSERT_EQ(copy.size(), size_t{1} << 20);
  EXPECT_EQ(copy.back(), (1 << 20) - 1);
  const LargeVector<std::int64_t> moved = std::move(copy);
  EXPECT_EQ(moved[12345], 12345);
}

TEST(LargeVector, AlignsEigenTypesOnBothPaths) {
  for (const size_t n : {size_t{3}, size_t{1} << 18}) {  // 96 B and 8 MB of quaternions
    LargeVector<Quat> q(n, Quat::Identity());
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(q.data()) % alignof(Quat), 0u) << n;
    EXPECT_EQ(q[n - 1].w(), 1.0);
    LargeVector<Vec3> x(n, Vec3(1, 2, 3));
    EXPECT_EQ(x[n / 2], Vec3(1, 2, 3));
  }
}

TEST(LargeVector, ExplicitValuesAreKeptAndEqualityIsByValue) {
  LargeVector<float> a(5, 2.5f), b(5, 2.5f);
  EXPECT_EQ(a, b);
  b[4] = 0.0f;
  EXPECT_NE(a, b);
  a.assign(size_t{1} << 20, 1.0f);  // 4 MB: own mapping, every element set
  EXPECT_EQ(a.front(), 1.0f);
  EXPECT_EQ(a.back(), 1.0f);
}

TEST(LargeVector, FreedMappingsAreReused) {
  if (!detail::large_arrays_use_own_mappings()) GTEST_SKIP() << "sanitizer build: operator new for every size";
  // 40 MiB: a size no other test here uses, so the kept mapping is the only candidate.
  constexpr size_t kDoubles = size_t{5} << 20;
  const void* first = nullptr;
  {
    LargeVector<double> a(kDoubles);
    first = a.data();
  }
  {
    LargeVector<double> b(kDoubles);  // the same size again: the kept mapping
    EXPECT_EQ(b.data(), first);
  }
  {
    LargeVector<double> c(kDoubles * 3 / 4);  // 30 MiB fits the kept 40 MiB mapping
    EXPECT_EQ(c.data(), first);
    std::fill(c.begin(), c.end(), 7.0);  // the whole (larger) mapping is writable
    EXPECT_EQ(c.back(), 7.0);
  }
  LargeVector<double> d(kDoubles);  // and it comes back whole after that
  EXPECT_EQ(d.data(), first);
  std::fill(d.begin(), d.end(), 1.0);
  EXPECT_EQ(d.back(), 1.0);
}

TEST(LargeVector, TheMappingFreedLastIsReusedFirst) {
  if (!detail::large_arrays_use_own_mappings()) GTEST_SKIP() << "sanitizer build: operator new for every size";
  // 12 MiB: no other test here keeps a mapping that fits it (12-24 MiB), nor asks for a
  // size that the two kept ones would fit.
  constexpr size_t kDoubles = size_t{3} << 19;
  auto a = std::make_unique<LargeVector<double>>(kDoubles);
  auto b = std::make_unique<LargeVector<double>>(kDoubles);
  const void* freed_first = a->data();
  const void* freed_last = b->data();
  ASSERT_NE(freed_first, freed_last);
  a.reset();
  b.reset();
  LargeVector<double> next(kDoubles);
  EXPECT_EQ(next.data(), freed_last);
  LargeVector<double> after(kDoubles);
  EXPECT_EQ(after.data(), freed_first);
}

}  // namespace
}  // namespace motionmill
