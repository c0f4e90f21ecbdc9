// Transfer (engine/retarget/transfer.h) per frame on a real clip: CMU 12_01 walk (31
// joints, configs/rigs/cmu.toml) onto a scaled copy of its skeleton (arms x1.3, legs
// x1.2), rest alignment bone_direction (arg 0) and none (arg 1, the seed's copy).
// BM_TransferAndFk adds the batched FK of the result (what the pipeline does for
// positions). Items = frames, so items_per_second is frames/s.
#include <benchmark/benchmark.h>

#include <memory>

#include "bench/bench_clip.h"
#include "engine/metrics/retarget_metrics.h"

namespace motionmill::bench {
namespace {

const RetargetedClip& clip(int alignment) {
  static std::unique_ptr<RetargetedClip> clips[2];
  std::unique_ptr<RetargetedClip>& c = clips[alignment];
  if (!c) {
    c = std::make_unique<RetargetedClip>();
    ScaleSpec scale;
    scale.entries = {{"arms", 1.3}, {"legs", 1.2}};
    RetargetOptions options;
    options.rest_alignment = alignment == 0 ? RestAlignment::kBoneDirection : RestAlignment::kNone;
    c->load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", scale, options);
  }
  return *c;
}

void BM_Transfer(benchmark::State& state) {
  const RetargetedClip& c = clip(static_cast<int>(state.range(0)));
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  state.SetLabel(state.range(0) == 0 ? "bone_direction" : "none");
  const long long frames = c.data.motion.num_frames();
  Motion out = make_target_motion(c.plan, c.data.motion);
  for (auto _ : state) {
    const Status st = transfer(c.plan, c.data.motion, c.reference_poses, c.ground, {0, frames}, out);
    if (!st.ok()) return state.SkipWithError(st.to_string().c_str());
    benchmark::DoNotOptimize(out.local_rotations.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

void BM_TransferAndFk(benchmark::State& state) {
  const RetargetedClip& c = clip(static_cast<int>(state.range(0)));
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  state.SetLabel(state.range(0) == 0 ? "bone_direction" : "none");
  const long long frames = c.data.motion.num_frames();
  Motion out = make_target_motion(c.plan, c.data.motion);
  std::vector<Quat> g(static_cast<size_t>(frames * c.target.num_joints()));
  std::vector<Vec3> p(g.size());
  for (auto _ : state) {
    Status st = transfer(c.plan, c.data.motion, c.reference_poses, c.ground, {0, frames}, out);
    if (st.ok()) st = forward_kinematics_batched(c.target, out, {0, frames}, g, p);
    if (!st.ok()) return state.SkipWithError(st.to_string().c_str());
    benchmark::DoNotOptimize(p.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * frames);
}

// The pipeline's quality metrics (engine/metrics/retarget_metrics.h) over the clip's
// transferred poses: they fit in L2, so this is the stage's cost with its inputs in cache.
void BM_MeasureRetarget(benchmark::State& state) {
  const RetargetedClip& c = clip(0);
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  for (auto _ : state) {
    const RetargetMetrics m = measure_retarget(c.plan, c.reference_poses, c.transfer, c.unconstrained, c.ground);
    benchmark::DoNotOptimize(m.max_direction_error_deg_per_frame.data());
  }
  state.SetItemsProcessed(state.iterations() * c.transfer.num_frames());
}

BENCHMARK(BM_Transfer)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TransferAndFk)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MeasureRetarget)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
