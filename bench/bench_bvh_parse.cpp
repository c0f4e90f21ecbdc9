// BVH parsing: parse_bvh on a shipped clip vs a bare std::from_chars loop over exactly the
// bytes of its MOTION rows (the limit: no reader can scan those numbers faster this way).
// Items = frames; bytes = MOTION row bytes for both, so MB/s and numbers/s compare directly.
// Report: parse_ratio = BM_BvhParse bytes/s / BM_FromCharsLimit bytes/s (DESIGN §9).
// BM_FastPathLimit is the same bare loop on the reader's own number path
// (detail::parse_decimal_fast, from_chars where it declines): the second limit.
#include <benchmark/benchmark.h>

#include <charconv>
#include <string>

#include <tbb/task_arena.h>

#include "io/bvh/bvh_reader.h"
#include "io/bvh/detail/bvh_number.h"
#include "io/common/text_file.h"
#include "io/common/sha256.h"

namespace motionmill::bench {
namespace {

const char* const kClips[] = {
    "tests/data/bvh/rokoko60_jesse_dance_yxz_100fps.bvh",  // 60 joints, 1007 frames, 1.4 MB
    "tests/data/bvh/meta27_walk_clap.bvh",                 // 27 joints, 1074 frames, 0.7 MB
};

struct Clip {
  std::string text;
  size_t rows_begin = 0;  // first byte after the "Frame Time:" line
  long long frames = 0;
  long long numbers = 0;
};

const Clip& clip(int index) {
  static Clip clips[std::size(kClips)];
  Clip& c = clips[index];
  if (c.text.empty()) {
    Result<std::string> text = io::read_file(std::string(MOTIONMILL_SOURCE_DIR) + "/" + kClips[index]);
    if (!text.ok()) return c;
    c.text = std::move(text).value();
    const size_t ft = c.text.find("Frame Time:");
    c.rows_begin = c.text.find('\n', ft) + 1;
    Result<io::BvhData> d = io::parse_bvh(c.text, kClips[index]);
    if (d.ok()) c.frames = d->motion.num_frames();
    size_t values = 0;
    if (d.ok()) {
      for (const auto& jc : d->channels) values += jc.channels.size();
    }
    c.numbers = c.frames * static_cast<long long>(values);
  }
  return c;
}

void set_counters(benchmark::State& state, const Clip& c) {
  const auto bytes = static_cast<long long>(c.text.size() - c.rows_begin);
  state.SetItemsProcessed(state.iterations() * c.frames);
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["numbers/s"] = benchmark::Counter(static_cast<double>(c.numbers) * static_cast<double>(state.iterations()),
                                                   benchmark::Counter::kIsRate);
}

void BM_BvhParse(benchmark::State& state) {
  const Clip& c = clip(static_cast<int>(state.range(0)));
  if (c.frames == 0) {
    state.SkipWithError("clip missing or unreadable");
    return;
  }
  state.SetLabel(kClips[state.range(0)]);
  for (auto _ : state) {
    Result<io::BvhData> d = io::parse_bvh(c.text, "bench.bvh");
    benchmark::DoNotOptimize(d);
  }
  set_counters(state, c);
}

// The parse plus the file's SHA-256 (the archive's source_sha256): hashed in step with the
// parse (BvhReadOptions::hash_sha256, what a library run does), and parsed then hashed in
// a separate pass (OpenSSL). Their difference to BM_BvhParse is the hash's cost.
void BM_BvhParseHashed(benchmark::State& state) {
  const Clip& c = clip(static_cast<int>(state.range(0)));
  if (c.frames == 0) return state.SkipWithError("clip missing or unreadable");
  io::BvhReadOptions options;
  options.hash_sha256 = true;
  for (auto _ : state) {
    Result<io::BvhData> d = io::parse_bvh(c.text, "bench.bvh", options);
    benchmark::DoNotOptimize(d);
  }
  set_counters(state, c);
}

void BM_BvhParseThenSha256(benchmark::State& state) {
  const Clip& c = clip(static_cast<int>(state.range(0)));
  if (c.frames == 0) return state.SkipWithError("clip missing or unreadable");
  for (auto _ : state) {
    Result<io::BvhData> d = io::parse_bvh(c.text, "bench.bvh");
    std::string digest = io::sha256_hex(c.text);
    benchmark::DoNotOptimize(d);
    benchmark::DoNotOptimize(digest);
  }
  set_counters(state, c);
}

void BM_FromCharsLimit(benchmark::State& state) {
  const Clip& c = clip(static_cast<int>(state.range(0)));
  if (c.frames == 0) {
    state.SkipWithError("clip missing or unreadable");
    return;
  }
  state.SetLabel(kClips[state.range(0)]);
  for (auto _ : state) {
    const char* p = c.text.data() + c.rows_begin;
    const char* const end = c.text.data() + c.text.size();
    double sum = 0;
    long long count = 0;
    while (p != end) {
      while (p != end && io::detail::is_space(*p)) ++p;
      if (p == end) break;
      double v;
      const auto r = std::from_chars(p, end, v);
      if (r.ec != std::errc()) break;
      sum += v;
      ++count;
      p = r.ptr;
    }
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(count);
  }
  set_counters(state, c);
}

void BM_FastPathLimit(benchmark::State& state) {
  const Clip& c = clip(static_cast<int>(state.range(0)));
  if (c.frames == 0) {
    state.SkipWithError("clip missing or unreadable");
    return;
  }
  state.SetLabel(kClips[state.range(0)]);
  for (auto _ : state) {
    const char* p = c.text.data() + c.rows_begin;
    const char* const end = c.text.data() + c.text.size();
    double sum = 0;
    long long count = 0;
    while (p != end) {
      while (p != end && io::detail::is_space(*p)) ++p;
      if (p == end) break;
      double v;
      if (const char* stop = io::detail::parse_decimal_fast(p, end, v)) {
        p = stop;
      } else {
        const auto r = std::from_chars(p, end, v);
        if (r.ec != std::errc()) break;
        p = r.ptr;
      }
      sum += v;
      ++count;
    }
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(count);
  }
  set_counters(state, c);
}

// A ~100 MB clip: the rokoko60 rows repeated (to ~70k frames), parsed on 1 or 2 threads
// (the parallel path; the ratio of the two is the parallel speed-up).
const Clip& long_clip() {
  static Clip c;
  if (c.text.empty()) {
    const Clip& base = clip(0);
    if (base.frames == 0) return c;
    const std::string_view rows(base.text.data() + base.rows_begin, base.text.size() - base.rows_begin);
    const size_t header_end = base.text.find("Frames:");
    const long long copies = (100LL << 20) / static_cast<long long>(rows.size()) + 1;
    std::string body;
    body.reserve(rows.size() * static_cast<size_t>(copies) + copies);
    for (long long i = 0; i < copies; ++i) {
      body += rows;
      if (body.back() != '\n') body += '\n';
    }
    c.frames = base.frames * copies;
    c.numbers = base.numbers * copies;
    const size_t ft = base.text.find("Frame Time:");
    const std::string frame_time(base.text.substr(ft, base.rows_begin - ft));
    c.text = base.text.substr(0, header_end) + "Frames: " + std::to_string(c.frames) + "\n" + frame_time;
    c.rows_begin = c.text.size();
    c.text += body;
  }
  return c;
}

void BM_BvhParseLong(benchmark::State& state) {
  const Clip& c = long_clip();
  if (c.frames == 0) {
    state.SkipWithError("clip missing or unreadable");
    return;
  }
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  state.SetLabel("rokoko60 x" + std::to_string(c.frames / clip(0).frames) + ", threads " + std::to_string(state.range(0)));
  for (auto _ : state) {
    Result<io::BvhData> d = arena.execute([&] { return io::parse_bvh(c.text, "bench.bvh"); });
    if (!d.ok()) {
      state.SkipWithError(d.status().to_string().c_str());
      return;
    }
    benchmark::DoNotOptimize(d);
  }
  set_counters(state, c);
}

BENCHMARK(BM_BvhParseLong)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BvhParse)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhParseHashed)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhParseThenSha256)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FromCharsLimit)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FastPathLimit)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
