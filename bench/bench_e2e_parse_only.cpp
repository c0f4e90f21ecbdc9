// Parse-only limit for the end-to-end bench (bench/e2e/run_e2e.sh), not a Google Benchmark:
// reads every given BVH file with io::read_bvh (file read + parse into Skeleton + Motion,
// exactly what a job's read stage does) in a tbb::parallel_for over files on T threads,
// and prints one line of key=value figures:
//   files= frames= bytes= seconds= frames_per_second= mb_per_second= peak_rss_bytes= threads=
// Usage: bench_e2e_parse_only [--threads T] [--repeat N] FILE.bvh... | DIR
//   --repeat N: parse the whole list N times and report the best (fastest) pass.
// Exit code 0, or 1 when a file fails to parse (its message on stderr), 2 on bad usage.
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include "io/bvh/bvh_reader.h"

namespace {

long long peak_rss_bytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  return static_cast<long long>(u.ru_maxrss) * 1024;  // Linux: kilobytes
}

int usage() {
  std::fprintf(stderr, "usage: bench_e2e_parse_only [--threads T] [--repeat N] FILE.bvh... | DIR\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1, repeat = 1;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--threads" || a == "--repeat") && i + 1 < argc) {
      const int v = std::atoi(argv[++i]);
      if (v < 1) return usage();
      (a == "--threads" ? threads : repeat) = v;
    } else if (!a.empty() && a[0] == '-') {
      return usage();
    } else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.path().extension() == ".bvh") files.push_back(e.path().string());
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) return usage();
  std::sort(files.begin(), files.end());
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads));
  double best = 0;
  long long frames = 0, bytes = 0;
  for (int pass = 0; pass < repeat; ++pass) {
    std::atomic<long long> frame_count{0}, byte_count{0}, failed{0};
    const auto t0 = std::chrono::steady_clock::now();
    tbb::parallel_for(size_t{0}, files.size(), [&](size_t i) {
      motionmill::Result<motionmill::io::BvhData> d = motionmill::io::read_bvh(files[i]);
      if (!d.ok()) {
        std::fprintf(stderr, "%s\n", d.status().to_string().c_str());
        ++failed;
        return;
      }
      frame_count += d->motion.num_frames();
      std::error_code ec;
      byte_count += static_cast<long long>(std::filesystem::file_size(files[i], ec));
    });
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (failed > 0) return 1;
    if (pass == 0 || s < best) best = s;
    frames = frame_count;
    bytes = byte_count;
  }
  std::printf("files=%zu frames=%lld bytes=%lld seconds=%.4f frames_per_second=%.1f mb_per_second=%.2f "
              "peak_rss_bytes=%lld threads=%d\n",
              files.size(), frames, bytes, best, best > 0 ? static_cast<double>(frames) / best : 0.0,
              best > 0 ? static_cast<double>(bytes) / best / 1e6 : 0.0, peak_rss_bytes(), threads);
  return 0;
}
