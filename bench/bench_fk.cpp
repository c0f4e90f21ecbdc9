// FK: scalar reference vs batched SoA (double, 4 lanes), plus the float 8-lane kernel.
// Items = frames, so items_per_second is frames/s.
#include <benchmark/benchmark.h>

#include "bench/bench_common.h"
#include "engine/kinematics/detail/fk_soa.h"
#include "engine/kinematics/fk.h"

namespace motionmill::bench {
namespace {

void BM_FkScalar(benchmark::State& state) {
  const Skeleton s = random_skeleton(static_cast<int>(state.range(0)));
  const long long frames = state.range(1);
  const Motion m = random_motion(s, frames);
  std::vector<Quat> g(static_cast<size_t>(frames * s.num_joints()));
  std::vector<Vec3> p(g.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(forward_kinematics(s, m, {0, frames}, g, p));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

void BM_FkBatched(benchmark::State& state) {
  const Skeleton s = random_skeleton(static_cast<int>(state.range(0)));
  const long long frames = state.range(1);
  const Motion m = random_motion(s, frames);
  std::vector<Quat> g(static_cast<size_t>(frames * s.num_joints()));
  std::vector<Vec3> p(g.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(forward_kinematics_batched(s, m, {0, frames}, g, p));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

// The kernel alone on data already in SoA form (float, 8 lanes): the compute limit.
void BM_FkSoaKernelFloat8(benchmark::State& state) {
  constexpr int L = 8;
  const Skeleton s = random_skeleton(static_cast<int>(state.range(0)));
  const int n = s.num_joints();
  const long long blocks = state.range(1) / L;
  std::vector<detail::SoaQuat<float, L>> local(static_cast<size_t>(n * blocks)), global(static_cast<size_t>(n));
  std::vector<detail::SoaVec3<float, L>> trans(static_cast<size_t>(n)), pos(static_cast<size_t>(n));
  for (auto& q : local)
    for (int l = 0; l < L; ++l) { q.w[l] = 0.5f; q.x[l] = 0.5f; q.y[l] = 0.5f; q.z[l] = 0.5f; }
  for (int j = 0; j < n; ++j)
    for (int l = 0; l < L; ++l) {
      trans[static_cast<size_t>(j)].x[l] = static_cast<float>(s.offset(j).x());
      trans[static_cast<size_t>(j)].y[l] = static_cast<float>(s.offset(j).y());
      trans[static_cast<size_t>(j)].z[l] = static_cast<float>(s.offset(j).z());
    }
  for (auto _ : state) {
    for (long long b = 0; b < blocks; ++b) {
      detail::soa_fk_block<float, L>(n, s.parents().data(), local.data() + b * n, trans.data(), global.data(),
                                     pos.data());
      benchmark::DoNotOptimize(pos.data());
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * blocks * L);
}

BENCHMARK(BM_FkScalar)->Args({31, 4096});
BENCHMARK(BM_FkBatched)->Args({31, 4096});
BENCHMARK(BM_FkSoaKernelFloat8)->Args({31, 4096});

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
