// HDF5 archive write (io/hdf5/archive_writer.h): write_clip of one 10k-frame clip (the CMU
// 12_01 walk retargeted and its 524 frames repeated; 31 joints; rotations, root
// translation and positions) into a fresh archive per iteration (create + skeleton + clip +
// close), deflate level 0 (no filters), 1 and 4 (shuffle + deflate). Bytes = the raw float32
// payload (F * (4J + 3 + 3J) * 4), so bytes_per_second is MB/s of payload; items = frames.
// Second argument: TBB threads (tbb::global_control) - compressed chunks are encoded in
// parallel inside write_clip (issue 7), so levels 1 and 4 should scale with it.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "bench/bench_clip.h"
#include "io/hdf5/archive_writer.h"

namespace motionmill::bench {
namespace {

constexpr long long kFrames = 10'000;

struct Payload {
  Skeleton skeleton;
  io::ClipRecord record;
  long long bytes = 0;
  std::string error;
};

const Payload& payload() {
  static std::unique_ptr<Payload> p;
  if (p) return *p;
  p = std::make_unique<Payload>();
  RetargetedClip c;
  ScaleSpec scale;
  scale.entries = {{"legs", 1.2}};
  if (!c.load("cmu_12_01_walk_cgspeed.bvh", "cmu.toml", scale)) {
    p->error = c.error;
    return *p;
  }
  p->skeleton = c.target;
  const int nj = c.target.num_joints();
  const long long src = c.transfer.num_frames();
  Motion m = make_rest_motion(c.target, kFrames, c.transfer.fps);
  p->record.positions.resize(static_cast<size_t>(kFrames * nj));
  for (long long f = 0; f < kFrames; ++f) {
    const long long s = f % src;
    m.root_translations[static_cast<size_t>(f)] = c.transfer.root_translations[static_cast<size_t>(s)];
    for (int j = 0; j < nj; ++j) {
      m.local_rotations[static_cast<size_t>(f * nj + j)] = c.transfer.local_rotations[static_cast<size_t>(s * nj + j)];
      p->record.positions[static_cast<size_t>(f * nj + j)] = c.unconstrained.position(s, j);
    }
  }
  p->record.name = "walk_10k";
  p->record.source = "cmu_12_01_walk_cgspeed.bvh";
  p->record.skeleton = "target";
  p->record.length_unit = "cm";
  p->record.motion = std::move(m);
  p->bytes = kFrames * (4LL * nj + 3 + 3LL * nj) * 4;
  return *p;
}

void BM_ArchiveWriteClip(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const int level = static_cast<int>(state.range(0));
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(1)));
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("motionmill_bench_hdf5_" + std::to_string(::getpid()) + ".h5")).string();
  io::ArchiveOptions options;
  options.compression = level;
  options.overwrite = true;
  std::uintmax_t file_bytes = 0;
  for (auto _ : state) {
    Result<io::ArchiveWriter> w = io::ArchiveWriter::create(path, options);
    if (!w.ok()) return state.SkipWithError(w.status().to_string().c_str());
    Status st = w->write_skeleton("target", p.skeleton);
    if (st.ok()) st = w->write_clip(p.record);
    if (st.ok()) st = w->close();
    if (!st.ok()) return state.SkipWithError(st.to_string().c_str());
    state.PauseTiming();
    std::error_code ec;
    file_bytes = std::filesystem::file_size(path, ec);
    std::filesystem::remove(path, ec);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.SetBytesProcessed(state.iterations() * p.bytes);
  state.counters["ratio"] = file_bytes > 0 ? static_cast<double>(p.bytes) / static_cast<double>(file_bytes) : 0;
}

BENCHMARK(BM_ArchiveWriteClip)
    ->ArgNames({"level", "threads"})
    ->ArgsProduct({{0, 1, 4}, {1, 2}})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
