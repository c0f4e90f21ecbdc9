#pragma once
// Chunk codec: the byte shuffle and deflate that HDF5's shuffle (H5Z_FILTER_SHUFFLE) and
// deflate (H5Z_FILTER_DEFLATE) filters apply to a chunk, done outside HDF5 so that the
// chunks of a dataset can be compressed in parallel and stored with H5Dwrite_chunk
// (issue 7). The stored bytes are exactly what the filter pipeline expects: any HDF5
// reader (h5py, h5dump) undoes them with the standard filters, no plugin.
//
// Why do it ourselves: the serial HDF5 build runs its filters on the calling thread, one
// chunk after the other, so a compressed write does not scale with threads.
// Deflate: level 1 (the fast setting) is our own encoder (io/hdf5/fast_deflate.h: greedy
// LZ77 and dynamic Huffman blocks per shuffled byte plane, ~2.4x libdeflate's level 1 on
// archive chunks, 0.6% larger); levels 2..9 are libdeflate's (libdeflate_zlib_compress,
// several times faster than zlib's compress2 at the same level). Both write a standard
// zlib stream (RFC 1950), which HDF5's deflate filter (zlib inflate) and h5py decode. The
// bytes differ from what HDF5's own filter (zlib compress2) would store for the same
// chunk; the decoded values are the same.
// Determinism: both encoders' output depends only on the level and the input (no threads,
// no global state, no timing inside them), and each chunk is encoded on its own, so the
// stored bytes do not depend on the thread count or the order of work. Levels 2..9 may
// differ between libdeflate versions (as zlib's could between zlib versions).
// (ISA-L's igzip was the level-1 encoder for a while: fast, but inside this program it
// now and then encoded a chunk as another valid stream of the same bytes, a cause not
// found; see the issue 7 notes. Deterministic archives come first.)
// Thread-safety: call from any thread. Each thread keeps its own libdeflate compressor
// per level, decompressor and scratch buffer (thread_local, made on first use, freed at
// thread exit); nothing is shared between threads.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/large_array.h"
#include "engine/core/result.h"

namespace motionmill::io::h5 {

// HDF5's shuffle: output byte b * n + i = input byte i * type_size + b for the
// n = in.size() / type_size whole elements; the trailing in.size() % type_size bytes are
// copied unchanged. type_size <= 1 or n <= 1 copies. out.size() must equal in.size().
void shuffle_bytes(std::span<const std::uint8_t> in, std::size_t type_size, std::span<std::uint8_t> out);
// The inverse of shuffle_bytes (same size rules).
void unshuffle_bytes(std::span<const std::uint8_t> in, std::size_t type_size, std::span<std::uint8_t> out);

// A zlib stream (RFC 1950, what H5Z_FILTER_DEFLATE inflates) of `in` at `level` 1..9
// (1: fast_deflate; 2..9: libdeflate's levels; the archive's contract is zlib's 1..9).
// Rejects a level outside 1..9 and an input larger than an HDF5 chunk (> 4 GiB - 1) with
// kInvalidArgument; kInternal if a compressor cannot be allocated.
Result<std::vector<std::uint8_t>> deflate_bytes(std::span<const std::uint8_t> in, int level);
// Inflates a zlib stream whose decoded size is known (`decoded_size`); kBadStructure when
// the stream is corrupt (bad header, data or Adler-32) or decodes to another size;
// bytes after the end of the stream are ignored (as zlib's uncompress does). Sizes over
// 4 GiB - 1 are kInvalidArgument. Used by tests and checks.
Result<std::vector<std::uint8_t>> inflate_bytes(std::span<const std::uint8_t> in, std::size_t decoded_size);

// One float32 chunk as the pipeline "shuffle, then deflate(level)" stores it: the
// values as IEEE little-endian bytes, shuffled with element size 4, deflated.
// `values` is the whole chunk (edge chunks padded by the caller to the full chunk size).
Result<std::vector<std::uint8_t>> encode_f32_chunk(std::span<const float> values, int level);
// The same stream into `out` (resized to it): a reused `out` costs no allocation, and
// neither the shuffle nor the stream is copied. Errors as deflate_bytes.
Status encode_f32_chunk_into(std::span<const float> values, int level, LargeVector<std::uint8_t>& out);

}  // namespace motionmill::io::h5
