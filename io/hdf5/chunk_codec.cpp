#include "io/hdf5/chunk_codec.h"

#include <zlib.h>

#include <bit>
#include <cstring>
#include <limits>
#include <string>

namespace motionmill::io::h5 {

namespace {

// The datasets are H5T_IEEE_F32LE and the chunk bytes are handed to HDF5 as stored, so
// memory floats must already be little-endian IEEE (true on every target we build for).
static_assert(std::endian::native == std::endian::little, "chunk_codec assumes a little-endian host");
static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559, "chunk_codec assumes IEEE float32");

Status codec_error(ErrorCode code, std::string message) { return Status(code, std::move(message)); }

}  // namespace

void shuffle_bytes(std::span<const std::uint8_t> in, std::size_t type_size, std::span<std::uint8_t> out) {
  const std::size_t n = type_size > 0 ? in.size() / type_size : 0;
  if (type_size <= 1 || n <= 1) {
    std::memcpy(out.data(), in.data(), in.size());
    return;
  }
  for (std::size_t b = 0; b < type_size; ++b) {
    std::uint8_t* dst = out.data() + b * n;
    const std::uint8_t* src = in.data() + b;
    for (std::size_t i = 0; i < n; ++i) dst[i] = src[i * type_size];
  }
  const std::size_t tail = in.size() - n * type_size;
  if (tail > 0) std::memcpy(out.data() + n * type_size, in.data() + n * type_size, tail);
}

void unshuffle_bytes(std::span<const std::uint8_t> in, std::size_t type_size, std::span<std::uint8_t> out) {
  const std::size_t n = type_size > 0 ? in.size() / type_size : 0;
  if (type_size <= 1 || n <= 1) {
    std::memcpy(out.data(), in.data(), in.size());
    return;
  }
  for (std::size_t b = 0; b < type_size; ++b) {
    const std::uint8_t* src = in.data() + b * n;
    std::uint8_t* dst = out.data() + b;
    for (std::size_t i = 0; i < n; ++i) dst[i * type_size] = src[i];
  }
  const std::size_t tail = in.size() - n * type_size;
  if (tail > 0) std::memcpy(out.data() + n * type_size, in.data() + n * type_size, tail);
}

Result<std::vector<std::uint8_t>> deflate_bytes(std::span<const std::uint8_t> in, int level) {
  if (level < 1 || level > 9)
    return codec_error(ErrorCode::kInvalidArgument, "deflate level " + std::to_string(level) + " is not in 1..9");
  if (in.size() > std::numeric_limits<uLong>::max() || in.size() > 0xffffffffull)
    return codec_error(ErrorCode::kInvalidArgument, "chunk of " + std::to_string(in.size()) +
                                                        " bytes is too large for zlib");
  uLongf out_size = compressBound(static_cast<uLong>(in.size()));
  std::vector<std::uint8_t> out(out_size);
  const int rc = compress2(out.data(), &out_size, in.data(), static_cast<uLong>(in.size()), level);
  if (rc != Z_OK)
    return codec_error(ErrorCode::kInternal, "zlib compress2 failed (code " + std::to_string(rc) + ")");
  out.resize(out_size);
  return out;
}

Result<std::vector<std::uint8_t>> inflate_bytes(std::span<const std::uint8_t> in, std::size_t decoded_size) {
  if (in.size() > 0xffffffffull || decoded_size > 0xffffffffull)
    return codec_error(ErrorCode::kInvalidArgument, "stream too large for zlib");
  std::vector<std::uint8_t> out(decoded_size + 1);  // +1: detects a stream that decodes to more
  uLongf out_size = static_cast<uLongf>(out.size());
  const int rc = uncompress(out.data(), &out_size, in.data(), static_cast<uLong>(in.size()));
  if (rc != Z_OK && rc != Z_BUF_ERROR)
    return codec_error(ErrorCode::kBadStructure, "corrupt zlib stream (code " + std::to_string(rc) + ")");
  if (rc == Z_BUF_ERROR || out_size != decoded_size)
    return codec_error(ErrorCode::kBadStructure, "zlib stream decodes to " +
                                                     std::string(rc == Z_BUF_ERROR ? "more than " : "") +
                                                     std::to_string(out_size) + " bytes, expected " +
                                                     std::to_string(decoded_size));
  out.resize(decoded_size);
  return out;
}

Result<std::vector<std::uint8_t>> encode_f32_chunk(std::span<const float> values, int level) {
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * sizeof(float));
  std::vector<std::uint8_t> shuffled(raw.size());
  shuffle_bytes(raw, sizeof(float), shuffled);
  return deflate_bytes(shuffled, level);
}

}  // namespace motionmill::io::h5
