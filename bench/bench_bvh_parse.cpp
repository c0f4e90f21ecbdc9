// BVH parsing: parse_bvh on a shipped clip vs a bare std::from_chars loop over exactly the
// bytes of its MOTION rows (the limit: no reader can scan those numbers faster this way).
// Items = frames; bytes = MOTION row bytes for both, so MB/s and numbers/s compare directly.
// Report: parse_ratio = BM_BvhParse bytes/s / BM_FromCharsLimit bytes/s (DESIGN §9).
#include <benchmark/benchmark.h>

#include <charconv>
#include <string>

#include "io/bvh/bvh_reader.h"
#include "io/bvh/detail/bvh_number.h"
#include "io/common/text_file.h"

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

BENCHMARK(BM_BvhParse)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FromCharsLimit)->DenseRange(0, static_cast<int>(std::size(kClips)) - 1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace motionmill::bench

BENCHMARK_MAIN();
