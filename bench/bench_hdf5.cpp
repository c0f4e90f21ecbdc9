// HDF5 archive write (io/hdf5/archive_writer.h): write_clip of one 10k-frame clip (the CMU
// 12_01 walk retargeted and its 524 frames repeated; 31 joints; rotations, root
// translation and positions) into a fresh archive per iteration (create + skeleton + clip +
// close), deflate level 0 (no filters), 1 and 4 (shuffle + deflate). Bytes = the raw float32
// payload (F * (4J + 3 + 3J) * 4), so bytes_per_second is MB/s of payload; items = frames.
// Second argument: TBB threads (tbb::global_control) - compressed chunks are encoded in
// parallel inside write_clip (issue 7), so levels 1 and 4 should scale with it.
//
// Codec only (no HDF5), on one chunk of that clip's local_rotations as write_clip makes it
// (1024 frames x 31 joints x 4 floats = 496 KiB, shuffled), so the zlib / libdeflate ratio
// is measured in the same run: BM_ZlibCompress2 (what HDF5's deflate filter and our codec
// before libdeflate called), BM_LibdeflateReused (one compressor, as the codec's
// thread_local one), BM_LibdeflateAllocPerCall (allocate + free a compressor per chunk: the
// cost the thread_local avoids), BM_DeflateBytes (h5::deflate_bytes, the codec's path with
// its output copy: level 1 is fast_deflate, 4 is libdeflate), BM_FastZlibCompress (level
// 1's own encoder, io/hdf5/fast_deflate.h, straight into a buffer, as BM_LibdeflateReused).
// Bytes = uncompressed chunk bytes; counter ratio = raw / compressed.
#include <benchmark/benchmark.h>
#include <libdeflate.h>
#include <tbb/global_control.h>
#include <zlib.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "bench/bench_clip.h"
#include "io/hdf5/archive_writer.h"
#include "io/hdf5/chunk_codec.h"
#include "io/hdf5/fast_deflate.h"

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

// One archive: create, the skeleton, the clip, close.
Status write_archive(const std::string& path, const io::ArchiveOptions& options, const Skeleton& skeleton,
                     const io::ClipRecord& record) {
  Result<io::ArchiveWriter> w = io::ArchiveWriter::create(path, options);
  if (!w.ok()) return w.status();
  MOTIONMILL_RETURN_IF_ERROR(w->write_skeleton("target", skeleton));
  MOTIONMILL_RETURN_IF_ERROR(w->write_clip(record));
  return w->close();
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
    if (const Status st = write_archive(path, options, p.skeleton, p.record); !st.ok())
      return state.SkipWithError(st.to_string().c_str());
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

// The constraint groups of a walking clip with automatic foot contacts (issue 7: ~13% of a
// contacts run): one archive per iteration holding the 10k-frame clip above plus
// state.range(0) constraint records shaped like the walk's (plants of 80 frames with one
// residual series and a `detected` attr; one whole-clip floor), level 0. Arg 0 is the clip
// alone, so the groups' cost is the difference within one run. Items = constraint groups.
void BM_ArchiveWriteConstraints(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const auto groups = static_cast<size_t>(state.range(0));
  io::ClipRecord record;
  record.name = p.record.name;
  record.source = p.record.source;
  record.skeleton = p.record.skeleton;
  record.length_unit = p.record.length_unit;
  record.motion = p.record.motion;
  record.positions = p.record.positions;
  for (size_t i = 0; i < groups; ++i) {
    io::ConstraintRecord c;
    const bool floor = i + 1 == groups;
    c.type = floor ? "floor" : "plant";
    c.joints = {i % 2 == 0 ? "LeftFoot" : "RightFoot"};
    c.first = floor ? 0 : static_cast<long long>(60 * i);
    c.last = floor ? kFrames - 1 : c.first + 79;
    c.weight = 1000;
    c.attrs = {{"detected", 1.0}, {"max_residual", 1e-5}};
    c.series = {{"residual", std::vector<float>(static_cast<size_t>(c.last - c.first + 1), 1e-5f)}};
    record.constraints.push_back(std::move(c));
  }
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("motionmill_bench_hdf5c_" + std::to_string(::getpid()) + ".h5")).string();
  io::ArchiveOptions options;
  options.compression = 0;
  options.overwrite = true;
  for (auto _ : state) {
    if (const Status st = write_archive(path, options, p.skeleton, record); !st.ok())
      return state.SkipWithError(st.to_string().c_str());
    state.PauseTiming();
    std::error_code ec;
    std::filesystem::remove(path, ec);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(groups));
}

BENCHMARK(BM_ArchiveWriteConstraints)->ArgName("groups")->Arg(0)->Arg(148)->Unit(benchmark::kMillisecond)->UseRealTime();


// The first full chunk of local_rotations (rows 0..1023, w x y z per joint), shuffled as
// encode_f32_chunk does before deflating.
const std::vector<std::uint8_t>& shuffled_chunk() {
  static std::vector<std::uint8_t> bytes;
  if (!bytes.empty()) return bytes;
  const Payload& p = payload();
  const auto nj = static_cast<size_t>(p.skeleton.num_joints());
  std::vector<float> values;
  values.reserve(1024 * nj * 4);
  for (size_t i = 0; i < 1024 * nj; ++i) {
    const Quat& q = p.record.motion.local_rotations[i];
    for (const double c : {q.w(), q.x(), q.y(), q.z()}) values.push_back(static_cast<float>(c));
  }
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * sizeof(float));
  bytes.resize(raw.size());
  io::h5::shuffle_bytes(raw, sizeof(float), bytes);
  return bytes;
}

void finish_codec(benchmark::State& state, size_t in_bytes, size_t out_bytes) {
  state.SetBytesProcessed(state.iterations() * static_cast<long long>(in_bytes));
  state.counters["ratio"] = out_bytes > 0 ? static_cast<double>(in_bytes) / static_cast<double>(out_bytes) : 0;
}

void BM_ZlibCompress2(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const std::vector<std::uint8_t>& in = shuffled_chunk();
  const int level = static_cast<int>(state.range(0));
  std::vector<std::uint8_t> out(compressBound(static_cast<uLong>(in.size())));
  uLongf n = 0;
  for (auto _ : state) {
    n = static_cast<uLongf>(out.size());
    if (compress2(out.data(), &n, in.data(), static_cast<uLong>(in.size()), level) != Z_OK)
      return state.SkipWithError("compress2 failed");
    benchmark::DoNotOptimize(out.data());
  }
  finish_codec(state, in.size(), n);
}

void BM_LibdeflateReused(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const std::vector<std::uint8_t>& in = shuffled_chunk();
  std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)> c(
      libdeflate_alloc_compressor(static_cast<int>(state.range(0))), libdeflate_free_compressor);
  if (!c) return state.SkipWithError("libdeflate_alloc_compressor failed");
  std::vector<std::uint8_t> out(libdeflate_zlib_compress_bound(c.get(), in.size()));
  size_t n = 0;
  for (auto _ : state) {
    n = libdeflate_zlib_compress(c.get(), in.data(), in.size(), out.data(), out.size());
    if (n == 0) return state.SkipWithError("libdeflate_zlib_compress failed");
    benchmark::DoNotOptimize(out.data());
  }
  finish_codec(state, in.size(), n);
}

void BM_LibdeflateAllocPerCall(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const std::vector<std::uint8_t>& in = shuffled_chunk();
  const int level = static_cast<int>(state.range(0));
  std::vector<std::uint8_t> out(libdeflate_zlib_compress_bound(nullptr, in.size()));
  size_t n = 0;
  for (auto _ : state) {
    libdeflate_compressor* c = libdeflate_alloc_compressor(level);
    if (c == nullptr) return state.SkipWithError("libdeflate_alloc_compressor failed");
    n = libdeflate_zlib_compress(c, in.data(), in.size(), out.data(), out.size());
    libdeflate_free_compressor(c);
    if (n == 0) return state.SkipWithError("libdeflate_zlib_compress failed");
    benchmark::DoNotOptimize(out.data());
  }
  finish_codec(state, in.size(), n);
}

// Level 1's encoder (io/hdf5/fast_deflate.h) on the same chunk, blocks per byte plane as
// encode_f32_chunk calls it.
void BM_FastZlibCompress(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const std::vector<std::uint8_t>& in = shuffled_chunk();
  const size_t plane = in.size() / sizeof(float);
  std::vector<std::uint8_t> out(io::h5::fast_zlib_bound(in.size(), plane));
  size_t n = 0;
  for (auto _ : state) {
    n = io::h5::fast_zlib_compress(in, plane, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  finish_codec(state, in.size(), n);
}

void BM_DeflateBytes(benchmark::State& state) {
  const Payload& p = payload();
  if (!p.error.empty()) return state.SkipWithError(p.error.c_str());
  const std::vector<std::uint8_t>& in = shuffled_chunk();
  const int level = static_cast<int>(state.range(0));
  size_t n = 0;
  for (auto _ : state) {
    Result<std::vector<std::uint8_t>> z = io::h5::deflate_bytes(in, level);
    if (!z.ok()) return state.SkipWithError(z.status().to_string().c_str());
    n = z->size();
    benchmark::DoNotOptimize(z->data());
  }
  finish_codec(state, in.size(), n);
}

BENCHMARK(BM_ZlibCompress2)->ArgName("level")->Arg(1)->Arg(4)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_LibdeflateReused)->ArgName("level")->Arg(1)->Arg(4)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_LibdeflateAllocPerCall)->ArgName("level")->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FastZlibCompress)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DeflateBytes)->ArgName("level")->Arg(1)->Arg(4)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
