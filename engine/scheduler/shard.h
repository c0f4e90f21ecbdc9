#pragma once
// Deterministic 1/N of a clip list for scale-out on existing launchers (Slurm arrays,
// srun, mpirun): shard K of N takes the clips whose sorted index i has i % N == K.

#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include "engine/core/result.h"

namespace motionmill {

struct Shard {
  int index = 0;  // K, 0-based
  int count = 1;  // N
  bool active() const { return count > 1; }
  bool contains(size_t clip_index) const { return static_cast<int>(clip_index % static_cast<size_t>(count)) == index; }
};

// "K/N" with 0 <= K < N.
Result<Shard> parse_shard(std::string_view text);

// From the launcher's environment, first match wins: SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT
// (minus SLURM_ARRAY_TASK_MIN),
// SLURM_PROCID/SLURM_NTASKS, OMPI_COMM_WORLD_RANK/OMPI_COMM_WORLD_SIZE, PMI_RANK/PMI_SIZE.
// `getenv` is injectable for tests. nullopt when none is set (or N == 1).
using GetEnv = const char* (*)(const char*);
std::optional<Shard> shard_from_environment(GetEnv getenv_fn = nullptr /* std::getenv */,
                                            std::string* out_source = nullptr);

// "out.h5" -> "out.shard-K-of-N.h5" (K 0-based as given to --shard).
std::string shard_archive_path(const std::string& path, const Shard& shard);

}  // namespace motionmill
