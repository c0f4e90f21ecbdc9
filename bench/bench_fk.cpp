// FK: scalar reference vs batched SoA (double, 4 lanes), plus the float 8-lane kernel, and the
// batched FK on a real clip with reused vs freshly allocated output (the pipeline's case).
// Items = frames, so items_per_second is frames/s.
#include <benchmark/benchmark.h>

#include "bench/bench_common.h"
#include "engine/kinematics/detail/fk_soa.h"
#include "engine/kinematics/fk.h"
#include "io/bvh/bvh_reader.h"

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

// The pipeline's case: a real clip (CMU 12_01 walk, 31 joints, its 524 frames repeated to
// arg 1 frames) into output buffers allocated per call, as compute_poses / the clip pipeline
// do per clip. Eigen's Quat and Vec3 leave memory untouched on resize, so the FK stores are
// the first touch of every page; blocks above glibc's mmap threshold (at most 32 MB) come
// fresh from the kernel each time. arg 0 = 0: buffers reused (warm), 1: fresh buffers per call
// (page faults included). 20k frames = 35 MB of output.
void BM_FkBatchedRealClip(benchmark::State& state) {
  static const Result<io::BvhData> d =
      io::read_bvh(std::string(MOTIONMILL_SOURCE_DIR) + "/tests/data/bvh/cmu_12_01_walk_cgspeed.bvh");
  if (!d.ok()) return state.SkipWithError(d.status().to_string().c_str());
  const Skeleton& s = d->skeleton;
  const long long frames = state.range(1);
  const int nj = s.num_joints();
  Motion m = make_rest_motion(s, frames, d->motion.fps);
  const long long src = d->motion.num_frames();
  for (long long f = 0; f < frames; ++f) {
    m.root_translations[static_cast<size_t>(f)] = d->motion.root_translations[static_cast<size_t>(f % src)];
    for (int j = 0; j < nj; ++j)
      m.local_rotations[static_cast<size_t>(f * nj + j)] =
          d->motion.local_rotations[static_cast<size_t>((f % src) * nj + j)];
  }
  const size_t n = static_cast<size_t>(frames * nj);
  const bool fresh = state.range(0) != 0;
  state.SetLabel(fresh ? "fresh output per call" : "output reused");
  std::vector<Quat> g(fresh ? 0 : n);
  std::vector<Vec3> p(fresh ? 0 : n);
  for (auto _ : state) {
    if (fresh) {
      std::vector<Quat>().swap(g);
      std::vector<Vec3>().swap(p);
      g.resize(n);
      p.resize(n);
    }
    benchmark::DoNotOptimize(forward_kinematics_batched(s, m, {0, frames}, g, p));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

BENCHMARK(BM_FkScalar)->Args({31, 4096});
BENCHMARK(BM_FkBatchedRealClip)->Args({0, 20000})->Args({1, 20000})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FkBatched)->Args({31, 4096});
BENCHMARK(BM_FkSoaKernelFloat8)->Args({31, 4096});

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
