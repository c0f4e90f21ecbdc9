#pragma once
// Whole-file reads into one buffer (parsers work on the bytes in place) and the
// atomic-replace write that never leaves a half-written file under the final name.

#include <string>
#include <string_view>

#include "engine/core/large_array.h"
#include "engine/core/result.h"

namespace motionmill::io {

// Reads the whole file. Rejects files larger than `max_bytes` (no unbounded allocation).
Result<std::string> read_file(const std::string& path, size_t max_bytes = size_t{8} << 30);

// The same for data files (motion clips, possibly hundreds of MB): one read straight into a
// huge-page-backed buffer, no intermediate copy. `max_bytes` as above.
Result<LargeVector<char>> read_file_bytes(const std::string& path, size_t max_bytes = size_t{8} << 30);

// Writes `contents` to `path` through `path.partial` + rename, so readers see either the
// old file or the whole new one.
Status write_file_atomic(const std::string& path, std::string_view contents);

}  // namespace motionmill::io
