#include "io/positions/positions.h"

#include <filesystem>

namespace motionmill::io {

Result<PositionsData> read_positions(const std::string& path, int expected_joints) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  ErrorContext ctx;
  ctx.file = path;
  if (ext != ".npy" && ext != ".csv")
    return Status(ErrorCode::kUnsupported,
                  "unknown positions file extension \"" + ext + "\" (expected .npy or .csv)", std::move(ctx));
  Result<PositionsData> data = ext == ".npy" ? read_npy(path) : read_csv(path);
  if (!data.ok() || expected_joints < 0 || data->num_joints == expected_joints) return data;
  return Status(ErrorCode::kBadStructure,
                "holds " + std::to_string(data->num_joints) + " joints (" + std::to_string(data->num_joints * 3) +
                    " values per frame), expected " + std::to_string(expected_joints) + " (the skeleton's joints, " +
                    std::to_string(expected_joints * 3) + " values per frame)",
                std::move(ctx));
}

}  // namespace motionmill::io
