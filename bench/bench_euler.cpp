// Euler -> quaternion per frame on a real clip (CMU 12_01 walk, 31 joints):
// engine/math/euler.h (libm sin/cos per axis) vs the BVH reader's fast path
// (io/bvh/detail/bvh_euler.h: vectorised half-angle sincos of a whole row, then the axis
// products in lanes over its joints). Items = frames, so items_per_second is frames/s; ns/frame = 1e9 / that.
// The angles are the clip's own (recovered from its rotations in each joint's declared
// order), so their range is what a reader sees.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench/bench_clip.h"
#include "engine/math/euler.h"
#include "io/bvh/detail/bvh_euler.h"

namespace motionmill::bench {
namespace {

struct EulerRows {
  std::vector<EulerOrder> orders;   // per rotated joint
  std::vector<EulerAxes> axes;      // per rotated joint
  std::vector<double> degrees;      // [F * 3 * joints], declared order per joint
  long long frames = 0;
  int joints = 0;
  std::string error;
};

const EulerRows& rows() {
  static const EulerRows r = [] {
    EulerRows out;
    Result<io::BvhData> d = io::read_bvh(source_path("tests/data/bvh/cmu_12_01_walk_cgspeed.bvh"));
    if (!d.ok()) {
      out.error = d.status().to_string();
      return out;
    }
    std::vector<int> rotated;
    for (size_t j = 0; j < d->channels.size(); ++j) {
      if (!d->channels[j].has_rotation()) continue;
      rotated.push_back(static_cast<int>(j));
      out.orders.push_back(d->channels[j].rotation_order);
      out.axes.push_back(euler_axes(d->channels[j].rotation_order));
    }
    out.joints = static_cast<int>(rotated.size());
    out.frames = d->motion.num_frames();
    const int nj = d->skeleton.num_joints();
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    for (long long f = 0; f < out.frames; ++f) {
      for (size_t k = 0; k < rotated.size(); ++k) {
        const Quat& q = d->motion.local_rotations[static_cast<size_t>(f * nj + rotated[k])];
        const Vec3 a = quat_to_euler(out.orders[k], q) * kDeg;
        out.degrees.insert(out.degrees.end(), {a.x(), a.y(), a.z()});
      }
    }
    return out;
  }();
  return r;
}

void BM_EulerLibm(benchmark::State& state) {
  const EulerRows& r = rows();
  if (!r.error.empty()) return state.SkipWithError(r.error.c_str());
  std::vector<Quat> out(static_cast<size_t>(r.joints));
  constexpr double kRad = 3.14159265358979323846 / 180.0;
  for (auto _ : state) {
    const double* a = r.degrees.data();
    for (long long f = 0; f < r.frames; ++f) {
      for (int j = 0; j < r.joints; ++j, a += 3)
        out[static_cast<size_t>(j)] = euler_to_quat(r.orders[static_cast<size_t>(j)], Vec3(a[0], a[1], a[2]) * kRad);
      benchmark::DoNotOptimize(out.data());
      benchmark::ClobberMemory();
    }
  }
  state.SetItemsProcessed(state.iterations() * r.frames);
  state.counters["joints"] = r.joints;
}

void BM_EulerReaderFastPath(benchmark::State& state) {
  const EulerRows& r = rows();
  if (!r.error.empty()) return state.SkipWithError(r.error.c_str());
  const auto nj = static_cast<size_t>(r.joints);
  const size_t stride = io::detail::plane_stride(nj), n = 3 * stride;
  // The reader's layout: a row's angles in three planes (p-th declared angle of every joint),
  // each padded to plane_stride.
  std::vector<double> planes(static_cast<size_t>(r.frames) * n, 0.0);
  for (long long f = 0; f < r.frames; ++f) {
    const size_t base = static_cast<size_t>(f) * n, in = static_cast<size_t>(f) * 3 * nj;
    for (size_t j = 0; j < nj; ++j)
      for (size_t p = 0; p < 3; ++p) planes[base + p * stride + j] = r.degrees[in + 3 * j + p];
  }
  std::vector<double> parity(nj);
  for (size_t j = 0; j < nj; ++j) parity[j] = io::detail::axes_parity(r.axes[j]);
  std::vector<double> s(n), c(n), products(4 * stride);
  std::vector<Quat> out(nj);
  for (auto _ : state) {
    for (long long f = 0; f < r.frames; ++f) {
      const double* a = planes.data() + static_cast<size_t>(f) * n;
      io::detail::half_angle_sincos_deg(a, s.data(), c.data(), n);
      io::detail::axis_products(s.data(), c.data(), parity.data(), nj, stride, products.data());
      for (size_t j = 0; j < nj; ++j)
        io::detail::store_quat_from_products(r.axes[j], products.data(), stride, j, out[j]);
      benchmark::DoNotOptimize(out.data());
      benchmark::ClobberMemory();
    }
  }
  state.SetItemsProcessed(state.iterations() * r.frames);
  state.counters["joints"] = r.joints;
}

BENCHMARK(BM_EulerLibm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EulerReaderFastPath)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
