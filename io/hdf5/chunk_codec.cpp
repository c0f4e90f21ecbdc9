#include "io/hdf5/chunk_codec.h"

#include <libdeflate.h>

#include <array>
#include <bit>
#include <cstddef>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include "io/hdf5/fast_deflate.h"

namespace motionmill::io::h5 {

namespace {

// The datasets are H5T_IEEE_F32LE and the chunk bytes are handed to HDF5 as stored, so
// memory floats must already be little-endian IEEE (true on every target we build for).
static_assert(std::endian::native == std::endian::little, "chunk_codec assumes a little-endian host");
static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559, "chunk_codec assumes IEEE float32");

Status codec_error(ErrorCode code, std::string message) { return Status(code, std::move(message)); }

// HDF5 stores a chunk's size in 32 bits; nothing larger can be a chunk.
constexpr std::size_t kMaxChunkBytes = 0xffffffffull;

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};
struct DecompressorFree {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// One compressor per level per thread, made on first use and freed at thread exit: a
// compressor is not safe to share between threads, and allocating one per chunk costs
// (see bench_hdf5 BM_LibdeflateAllocPerCall). The output depends only on level and input,
// so which thread's compressor encodes a chunk does not change its bytes.
libdeflate_compressor* thread_compressor(int level) {
  thread_local std::array<std::unique_ptr<libdeflate_compressor, CompressorFree>, 10> compressors;
  auto& c = compressors[static_cast<std::size_t>(level)];
  if (!c) c.reset(libdeflate_alloc_compressor(level));
  return c.get();
}

libdeflate_decompressor* thread_decompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorFree> d;
  if (!d) d.reset(libdeflate_alloc_decompressor());
  return d.get();
}

LargeVector<std::uint8_t>& thread_scratch() {
  thread_local LargeVector<std::uint8_t> scratch;
  return scratch;
}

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

namespace {

// `segment`: level 1 starts a new block at each multiple of it (a shuffled chunk's byte
// planes); 0 for none. Levels 2..9 ignore it.
Status deflate_into(std::span<const std::uint8_t> in, int level, std::size_t segment, LargeVector<std::uint8_t>& out) {
  if (level < 1 || level > 9)
    return codec_error(ErrorCode::kInvalidArgument, "deflate level " + std::to_string(level) + " is not in 1..9");
  if (in.size() > kMaxChunkBytes)
    return codec_error(ErrorCode::kInvalidArgument, "chunk of " + std::to_string(in.size()) +
                                                        " bytes is larger than an HDF5 chunk can be (4 GiB)");
  if (level == 1) {
    out.resize(fast_zlib_bound(in.size(), segment));
    out.resize(fast_zlib_compress(in, segment, out.data()));
    return {};
  }
  libdeflate_compressor* c = thread_compressor(level);
  if (c == nullptr)
    return codec_error(ErrorCode::kInternal, "cannot allocate a libdeflate compressor (level " +
                                                 std::to_string(level) + ", out of memory)");
  // Straight into `out`, sized to the worst case (LargeVector does not zero-fill it; a
  // reused buffer does not reallocate), then cut to the stream.
  const std::size_t bound = libdeflate_zlib_compress_bound(c, in.size());
  out.resize(bound);
  const std::size_t n = libdeflate_zlib_compress(c, in.data(), in.size(), out.data(), bound);
  if (n == 0)  // cannot happen with a buffer of compress_bound bytes
    return codec_error(ErrorCode::kInternal, "libdeflate_zlib_compress did not fit its own bound of " +
                                                 std::to_string(bound) + " bytes");
  out.resize(n);
  return {};
}

}  // namespace

Result<std::vector<std::uint8_t>> deflate_bytes(std::span<const std::uint8_t> in, int level) {
  LargeVector<std::uint8_t>& scratch = thread_scratch();
  MOTIONMILL_RETURN_IF_ERROR(deflate_into(in, level, 0, scratch));
  return std::vector<std::uint8_t>(scratch.begin(), scratch.end());
}

Result<std::vector<std::uint8_t>> inflate_bytes(std::span<const std::uint8_t> in, std::size_t decoded_size) {
  if (in.size() > kMaxChunkBytes || decoded_size > kMaxChunkBytes)
    return codec_error(ErrorCode::kInvalidArgument, "stream or decoded size larger than an HDF5 chunk can be (4 GiB)");
  libdeflate_decompressor* d = thread_decompressor();
  if (d == nullptr) return codec_error(ErrorCode::kInternal, "cannot allocate a libdeflate decompressor (out of memory)");
  std::vector<std::uint8_t> out(decoded_size);
  // With an actual-size pointer libdeflate reports a shorter stream as success with its
  // size and a longer one as LIBDEFLATE_INSUFFICIENT_SPACE, so both mismatches are told apart.
  std::size_t actual = 0;
  const libdeflate_result rc = libdeflate_zlib_decompress(d, in.data(), in.size(), out.data(), out.size(), &actual);
  if (rc == LIBDEFLATE_INSUFFICIENT_SPACE)
    return codec_error(ErrorCode::kBadStructure, "zlib stream decodes to more than " + std::to_string(decoded_size) +
                                                     " bytes, expected " + std::to_string(decoded_size));
  if (rc != LIBDEFLATE_SUCCESS)
    return codec_error(ErrorCode::kBadStructure, "corrupt zlib stream (libdeflate result " +
                                                     std::to_string(static_cast<int>(rc)) + ")");
  if (actual != decoded_size)
    return codec_error(ErrorCode::kBadStructure, "zlib stream decodes to " + std::to_string(actual) +
                                                     " bytes, expected " + std::to_string(decoded_size));
  return out;
}

Status encode_f32_chunk_into(std::span<const float> values, int level, LargeVector<std::uint8_t>& out) {
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * sizeof(float));
  // This thread's shuffle buffer: no allocation nor zero-fill per chunk.
  thread_local LargeVector<std::uint8_t> shuffled;
  shuffled.resize(raw.size());
  shuffle_bytes(raw, sizeof(float), shuffled);
  return deflate_into(shuffled, level, values.size(), out);
}

Result<std::vector<std::uint8_t>> encode_f32_chunk(std::span<const float> values, int level) {
  LargeVector<std::uint8_t>& scratch = thread_scratch();
  MOTIONMILL_RETURN_IF_ERROR(encode_f32_chunk_into(values, level, scratch));
  return std::vector<std::uint8_t>(scratch.begin(), scratch.end());
}

}  // namespace motionmill::io::h5
