// One constrained frame solved with engine/solver/solve_frame.h, LM vs gradient descent.
//   touch: meta27_walk_clap.bvh, arms x1.3, the clap at frame 317 (a two-hand touch over
//          frames [312, 324], reference distance, meet at the midpoint);
//   plant: cmu_12_01_walk_cgspeed.bvh, legs x0.8, automatic foot contacts
//          (detect_contacts), the middle frame of the first plant span.
// Args: (problem 0 = touch / 1 = plant, method 0 = LM / 1 = GD, max_iterations).
// Solver options are the job defaults (soft, lambda 1000, tolerance 1e-6) except
// max_iterations. Each iteration restarts from the frame's transferred pose, so every
// iteration is one full solve. Items = solved frames, so items_per_second is solved
// frames/s. Counters: iterations (solver iterations per solve), E0 / E (initial and final
// objective): GD "to the same objective" means its E reaches LM's.
// The plant frame goes through the limb start (engine/solver/limb_start.h) with LM; GD
// never does (the baseline).
// BM_RefineClipFeet/0|1|2: refine_clip over the whole walk with its detected contacts, soft
// (the job default, as the end-to-end contacts run), hard (as
// configs/jobs/feet_cmu_walk.toml), or soft without the limb start (the plain
// warm-started LM, for the ratio in the same run); warm starts within 256-frame chunks;
// items = constrained frames; on one worker thread (per-core figures).
#include <benchmark/benchmark.h>

#include <memory>

#include <tbb/global_control.h>

#include "bench/bench_clip.h"
#include "engine/constraints/contact_detection.h"
#include "engine/solver/refine_clip.h"
#include "engine/solver/solve_frame.h"

namespace motionmill::bench {
namespace {

struct SolveCase {
  RetargetedClip clip;
  std::unique_ptr<ClipConstraints> constraints;
  long long frame = 0;
  std::string error;
};

std::unique_ptr<SolveCase> make_touch() {
  auto c = std::make_unique<SolveCase>();
  ScaleSpec arms;
  arms.entries = {{"arms", 1.3}};
  if (!c->clip.load("meta27_walk_clap.bvh", "meta27.toml", arms)) {
    c->error = c->clip.error;
    return c;
  }
  Constraint touch;
  touch.type = ConstraintType::kTouch;
  touch.joints = {c->clip.joint("LeftHand"), c->clip.joint("RightHand")};
  touch.first = 312;
  touch.last = 324;
  Result<ClipConstraints> cc = ClipConstraints::build({touch}, c->clip.context());
  if (!cc.ok()) {
    c->error = cc.status().to_string();
    return c;
  }
  c->constraints = std::make_unique<ClipConstraints>(std::move(cc).value());
  c->frame = 317;
  return c;
}

std::vector<JointIndex> feet_of(const RetargetedClip& c) {
  std::vector<JointIndex> feet;
  for (const char* key : {"LeftFoot", "LeftToes", "RightFoot", "RightToes"}) {
    const JointIndex j = c.joint(key);
    if (j != kNoParent) feet.push_back(j);
  }
  return feet;
}

std::unique_ptr<SolveCase> make_plant() {
  auto c = std::make_unique<SolveCase>();
  ScaleSpec legs;
  legs.entries = {{"legs", 0.8}};
  if (!c->clip.load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", legs)) {
    c->error = c->clip.error;
    return c;
  }
  const RetargetedClip& k = c->clip;
  const std::vector<Constraint> contacts =
      detect_contacts(k.data.skeleton, k.reference_poses, k.data.motion.fps, k.plan.mapping.reference_of_target,
                      k.target, feet_of(k), ContactDetectionOptions{});
  std::vector<Constraint> plants;
  for (const Constraint& x : contacts)
    if (x.type == ConstraintType::kPlant) plants.push_back(x);
  if (plants.empty()) {
    c->error = "no plant detected";
    return c;
  }
  Result<ClipConstraints> cc = ClipConstraints::build({plants.front()}, k.context());
  if (!cc.ok()) {
    c->error = cc.status().to_string();
    return c;
  }
  c->constraints = std::make_unique<ClipConstraints>(std::move(cc).value());
  c->frame = (plants.front().first + plants.front().last) / 2;
  return c;
}

const SolveCase& solve_case(int problem) {
  static std::unique_ptr<SolveCase> cases[2];
  if (!cases[problem]) cases[problem] = problem == 0 ? make_touch() : make_plant();
  return *cases[problem];
}

void BM_SolveFrame(benchmark::State& state) {
  const SolveCase& c = solve_case(static_cast<int>(state.range(0)));
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  SolverOptions options;
  options.method = state.range(1) == 0 ? SolverOptions::Method::kLevenbergMarquardt
                                       : SolverOptions::Method::kGradientDescent;
  options.max_iterations = static_cast<int>(state.range(2));
  state.SetLabel(std::string(state.range(0) == 0 ? "touch" : "plant") + (state.range(1) == 0 ? " LM" : " GD"));
  const Skeleton& target = c.clip.target;
  const Motion& m = c.clip.transfer;
  const auto terms = c.constraints->terms(c.frame);
  SolveWorkspace ws(target, c.constraints->max_rows());
  const auto init = m.frame_rotations(c.frame);
  std::vector<Quat> rot(init.begin(), init.end());
  SolveReport report;
  for (auto _ : state) {
    std::copy(init.begin(), init.end(), rot.begin());
    Vec3 root = m.root_translations[static_cast<size_t>(c.frame)];
    const Status st = solve_frame(target, terms, options, rot, root, m.frame_translations(c.frame), ws, report);
    if (!st.ok()) return state.SkipWithError(st.to_string().c_str());
    benchmark::DoNotOptimize(rot.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["iterations"] = report.iterations;
  state.counters["E0"] = report.initial_cost;
  state.counters["E"] = report.final_cost;
  state.counters["converged"] = report.converged ? 1 : 0;
}

void BM_RefineClipFeet(benchmark::State& state) {
  // One worker: refine_clip runs its chunks in a parallel_for, and the time reported is the
  // calling thread's, so with the default arena half of the work (on the second core) did
  // not show (session 10's figures: 2 cores' work per main-thread second).
  const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  static std::unique_ptr<SolveCase> c;
  static std::unique_ptr<ClipConstraints> all;
  if (!c) {
    c = make_plant();
    if (c->error.empty()) {
      const RetargetedClip& k = c->clip;
      const std::vector<Constraint> contacts =
          detect_contacts(k.data.skeleton, k.reference_poses, k.data.motion.fps, k.plan.mapping.reference_of_target,
                          k.target, feet_of(k), ContactDetectionOptions{});
      Result<ClipConstraints> cc = ClipConstraints::build(contacts, k.context());
      if (cc.ok()) all = std::make_unique<ClipConstraints>(std::move(cc).value());
      else c->error = cc.status().to_string();
    }
  }
  if (!c->error.empty()) return state.SkipWithError(c->error.c_str());
  const long long frames = c->clip.transfer.num_frames();
  long long constrained = 0;
  for (long long f = 0; f < frames; ++f) constrained += all->active(f) ? 1 : 0;
  // Arg 0: soft (the job default, what the end-to-end contacts run uses); 1: hard;
  // 2: soft without the limb start (plain warm-started LM, the solver before it).
  SolverOptions options;
  if (state.range(0) == 1) options.mode = SolverOptions::Mode::kHard;
  options.limb_start = state.range(0) != 2;
  state.SetLabel(state.range(0) == 1 ? "hard" : state.range(0) == 2 ? "soft, no limb start" : "soft");
  std::vector<SolveReport> reports(static_cast<size_t>(frames));
  Motion refined = c->clip.transfer;
  for (auto _ : state) {
    state.PauseTiming();
    refined.local_rotations = c->clip.transfer.local_rotations;
    refined.root_translations = c->clip.transfer.root_translations;
    state.ResumeTiming();
    const Status st = refine_clip(c->clip.target, *all, options, {0, frames}, refined, reports);
    if (!st.ok()) return state.SkipWithError(st.to_string().c_str());
    benchmark::DoNotOptimize(refined.local_rotations.data());
  }
  double iterations = 0;
  for (long long f = 0; f < frames; ++f)
    if (all->active(f)) iterations += reports[static_cast<size_t>(f)].iterations;
  state.SetItemsProcessed(state.iterations() * constrained);
  state.counters["constrained_frames"] = static_cast<double>(constrained);
  state.counters["mean_iterations"] = constrained > 0 ? iterations / static_cast<double>(constrained) : 0;
}

BENCHMARK(BM_SolveFrame)
    ->Args({0, 0, 100})
    ->Args({0, 1, 100})
    ->Args({0, 1, 20000})
    ->Args({1, 0, 100})
    ->Args({1, 1, 100})
    ->Args({1, 1, 20000})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RefineClipFeet)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
