#pragma once
// A fast, deterministic deflate encoder for the archive's compression level 1 (issue 7).
//
// Why our own: with libdeflate's level 1 (~110 MB/s per core on shuffled float chunks)
// deflate was ~60% of a compressed job's time; this encoder is ~2.4x faster on archive
// chunks for 0.6-1.5% more bytes. ISA-L's igzip was fast enough but not deterministic
// inside this program (issue 7 notes), and Debian 12 ships no zlib-ng. The output is a
// standard zlib stream (RFC 1950/1951), which HDF5's deflate filter, zlib, libdeflate and
// h5py inflate; only the encoder is ours.
//
// How: one pass of greedy LZ77 matching (4-byte hash, one candidate per bucket, every
// matched position inserted, 32 KiB window), then one dynamic-Huffman block per segment
// of the input (per shuffled byte plane: each has its own statistics), or a stored block
// where that is smaller. (Longer strides through unmatched bytes, as LZ4 takes, cost too
// much ratio on position chunks, where matches follow long random runs: a stride growing
// every 8 misses ran ~1.4x faster and lost 9% of the ratio; every 512 misses, 2% for no
// measurable speed.) The output depends only on the input and the segment size: no state
// survives a call, nothing depends on threads or addresses.
// Thread-safety: call from any thread; each thread keeps its own scratch (thread_local).

#include <cstddef>
#include <cstdint>
#include <span>

namespace motionmill::io::h5 {

// Bytes `out` must hold for fast_zlib_compress of `in_size` bytes with blocks split at
// multiples of `segment` (0: no split): the stored-block worst case plus slack for the
// encoder's 8-byte writes.
std::size_t fast_zlib_bound(std::size_t in_size, std::size_t segment);

// Writes a zlib stream of `in` to `out` (at least fast_zlib_bound bytes) and returns its
// size. No block spans a multiple of `segment` bytes (0: blocks are cut only by the
// encoder's own limit), so each segment gets its own Huffman codes.
std::size_t fast_zlib_compress(std::span<const std::uint8_t> in, std::size_t segment,
                               std::uint8_t* out);

namespace detail {
// Huffman code lengths for `freq` (symbols with frequency 0 get length 0), none longer
// than `max_len`: the optimal code, or, where that is too deep, the optimal code of the
// frequencies halved until it fits (always a complete prefix code). Needs at least two
// non-zero frequencies and freq.size() <= 288; lens.size() == freq.size().
void huffman_code_lengths(std::span<const std::uint32_t> freq, int max_len,
                          std::span<std::uint8_t> lens);
}  // namespace detail

}  // namespace motionmill::io::h5
