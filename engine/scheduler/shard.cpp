#include "engine/scheduler/shard.h"

#include <charconv>

namespace motionmill {

namespace {
std::optional<int> to_int(std::string_view s) {
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}
}  // namespace

Result<Shard> parse_shard(std::string_view text) {
  const size_t slash = text.find('/');
  const auto bad = [&] {
    return error(ErrorCode::kInvalidArgument,
                 "--shard: expected K/N with 0 <= K < N, got \"" + std::string(text) + "\"");
  };
  if (slash == std::string_view::npos) return bad();
  const auto k = to_int(text.substr(0, slash));
  const auto n = to_int(text.substr(slash + 1));
  if (!k || !n || *n < 1 || *k < 0 || *k >= *n) return bad();
  return Shard{*k, *n};
}

std::optional<Shard> shard_from_environment(GetEnv getenv_fn, std::string* out_source) {
  if (!getenv_fn) getenv_fn = [](const char* name) -> const char* { return std::getenv(name); };
  static constexpr const char* kPairs[][2] = {{"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT"},
                                              {"SLURM_PROCID", "SLURM_NTASKS"},
                                              {"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"},
                                              {"PMI_RANK", "PMI_SIZE"}};
  for (const auto& pair : kPairs) {
    const char* k = getenv_fn(pair[0]);
    const char* n = getenv_fn(pair[1]);
    if (!k || !n) continue;
    auto ki = to_int(k);
    const auto ni = to_int(n);
    // Slurm array ids need not start at 0 (--array=1-64): count from the array's minimum.
    if (ki && std::string_view(pair[0]) == "SLURM_ARRAY_TASK_ID") {
      if (const char* lo = getenv_fn("SLURM_ARRAY_TASK_MIN")) {
        if (const auto m = to_int(lo)) *ki -= *m;
      }
    }
    if (!ki || !ni || *ni < 1 || *ki < 0 || *ki >= *ni) continue;
    if (*ni == 1) return std::nullopt;
    if (out_source) *out_source = std::string(pair[0]) + "/" + pair[1];
    return Shard{*ki, *ni};
  }
  return std::nullopt;
}

std::string shard_archive_path(const std::string& path, const Shard& shard) {
  const std::string tag = ".shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count);
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + tag;
  return path.substr(0, dot) + tag + path.substr(dot);
}

}  // namespace motionmill
