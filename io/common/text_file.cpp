#include "io/common/text_file.h"

#include <cerrno>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace motionmill::io {

namespace {
Status io_error(const std::string& path, const std::string& what) {
  ErrorContext ctx;
  ctx.file = path;
  return Status(ErrorCode::kIo, what, std::move(ctx));
}
}  // namespace

Result<LargeVector<char>> read_file_bytes(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return io_error(path, "is a directory, expected a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return io_error(path, std::string("cannot open: ") + std::strerror(errno));
  long size = -1;
  if (std::fseek(f, 0, SEEK_END) == 0) size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  if (size > 0 && static_cast<size_t>(size) > max_bytes) {
    std::fclose(f);
    return io_error(path, "file is " + std::to_string(size) + " bytes, larger than the limit of " +
                              std::to_string(max_bytes));
  }
  // The size is a hint (pipes and special files report none or change while read): read
  // until EOF, growing past it if needed, never beyond max_bytes. One byte more than the
  // hint, so that a file of the size it reports is read without growing the buffer (the
  // doubling would copy the whole file into a mapping twice its size).
  LargeVector<char> data(
      std::min(max_bytes, size > 0 ? static_cast<size_t>(size) + 1 : size_t{1} << 16));
  size_t used = 0;
  for (;;) {
    if (used == data.size()) {
      if (data.size() >= max_bytes) {
        if (std::fgetc(f) == EOF) break;
        std::fclose(f);
        return io_error(path, "file is larger than the limit of " + std::to_string(max_bytes) + " bytes");
      }
      data.resize(std::min(max_bytes, 2 * data.size()));
    }
    const size_t got = std::fread(data.data() + used, 1, data.size() - used, f);
    used += got;
    if (got == 0) break;
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return io_error(path, "read failed");
  data.resize(used);
  return data;
}

Result<std::string> read_file(const std::string& path, size_t max_bytes) {
  MOTIONMILL_ASSIGN_OR_RETURN(const LargeVector<char> bytes, read_file_bytes(path, max_bytes));
  return std::string(bytes.data(), bytes.size());
}

Status write_file_atomic(const std::string& path, std::string_view contents) {
  const std::string tmp = path + ".partial";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return io_error(tmp, std::string("cannot create: ") + std::strerror(errno));
  const bool wrote = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    std::remove(tmp.c_str());
    return io_error(tmp, "write failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return io_error(path, "cannot rename into place: " + ec.message());
  return {};
}

}  // namespace motionmill::io
