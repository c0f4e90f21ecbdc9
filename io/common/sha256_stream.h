#pragma once
// SHA-256 (FIPS 180-4) of one byte string, hashed in step with its reader: the BVH parser
// calls advance_to() every eighth number, and each call hashes at most one 64-byte block.
// A separate pass over the file took ~30% of a retarget's read stage (issue 7); in step,
// about a fifth of it hides under the parse (bench_bvh_parse: BM_BvhParseHashed against
// BM_BvhParseThenSha256). Finer steps (a quarter block every two numbers, or four rounds
// every number) hid no more: the rounds compete with the parse for the core.
//
// Built with the CPU's SHA extensions (-march=native on a CPU that has them, __SHA__);
// elsewhere advance_to() does nothing and finish() hashes the whole string with OpenSSL.
// Either way finish() returns the digest of the whole string as 64 lower-case hex digits,
// the same as sha256_hex().

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "io/common/sha256.h"

#if defined(__SHA__) && defined(__SSE4_1__)
#include <immintrin.h>
#define MOTIONMILL_SHA256_STREAM 1
#endif

namespace motionmill::io::detail {

#if defined(MOTIONMILL_SHA256_STREAM)

inline constexpr bool kSha256InStep = true;

class Sha256Stream {
 public:
  explicit Sha256Stream(std::string_view bytes)
      : begin_(bytes.data()), next_(bytes.data()), end_(bytes.data() + bytes.size()) {}

  // Hashes the next block if all of it lies before `p`.
  void advance_to(const char* p) {
    if (p - next_ >= 64) {
      compress(reinterpret_cast<const unsigned char*>(next_));
      next_ += 64;
    }
  }
  // Hashes every whole block before `p`.
  void catch_up_to(const char* p) {
    while (p - next_ >= 64) advance_to(p);
  }

  // The rest of the string, its padding, and the digest.
  std::string finish() {
    catch_up_to(end_);
    // The tail, 0x80, zeros, and the length in bits (big-endian): one or two blocks.
    unsigned char last[128] = {};
    const auto tail = static_cast<size_t>(end_ - next_);
    if (tail > 0) std::memcpy(last, next_, tail);
    last[tail] = 0x80;
    const size_t padded = tail + 1 + 8 <= 64 ? 64 : 128;
    const std::uint64_t bits = static_cast<std::uint64_t>(end_ - begin_) * 8;
    for (int i = 0; i < 8; ++i) last[padded - 1 - static_cast<size_t>(i)] = static_cast<unsigned char>(bits >> (8 * i));
    for (size_t at = 0; at < padded; at += 64) compress(last + at);

    // abef holds A B E F in lanes 3 2 1 0, cdgh C D G H.
    alignas(16) std::uint32_t abef[4], cdgh[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(abef), abef_);
    _mm_store_si128(reinterpret_cast<__m128i*>(cdgh), cdgh_);
    const std::uint32_t words[8] = {abef[3], abef[2], cdgh[3], cdgh[2], abef[1], abef[0], cdgh[1], cdgh[0]};
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out(64, '0');
    for (size_t i = 0; i < 64; ++i) out[i] = kHex[(words[i / 8] >> (28 - 4 * (i % 8))) & 0xf];
    return out;
  }

 private:
  // Sixty-four rounds on one block, four at a time: the message schedule in four registers
  // (W[4g..4g+3] replaces W[4g-16..4g-13]), two rounds per sha256rnds2.
  void compress(const unsigned char* block) {
    alignas(16) static constexpr std::uint32_t kRound[64] = {
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
        0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
        0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
        0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
        0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
        0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
        0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
    const __m128i swap = _mm_set_epi64x(0x0c0d0e0f08090a0bLL, 0x0405060700010203LL);  // big-endian words
    __m128i w[4];
    for (int i = 0; i < 4; ++i)
      w[i] = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(block + 16 * i)), swap);
    __m128i abef = abef_, cdgh = cdgh_;
#pragma GCC unroll 16
    for (int g = 0; g < 16; ++g) {
      if (g >= 4) {
        // W[t] = s1(W[t-2]) + W[t-7] + s0(W[t-15]) + W[t-16], four t at once.
        const __m128i older = _mm_sha256msg1_epu32(w[g & 3], w[(g + 1) & 3]);
        const __m128i minus7 = _mm_alignr_epi8(w[(g + 3) & 3], w[(g + 2) & 3], 4);
        w[g & 3] = _mm_sha256msg2_epu32(_mm_add_epi32(older, minus7), w[(g + 3) & 3]);
      }
      __m128i wk = _mm_add_epi32(w[g & 3], _mm_load_si128(reinterpret_cast<const __m128i*>(kRound + 4 * g)));
      cdgh = _mm_sha256rnds2_epu32(cdgh, abef, wk);  // now A B E F after two rounds
      wk = _mm_shuffle_epi32(wk, 0x0E);
      abef = _mm_sha256rnds2_epu32(abef, cdgh, wk);  // the old A B E F are C D G H now
    }
    abef_ = _mm_add_epi32(abef_, abef);
    cdgh_ = _mm_add_epi32(cdgh_, cdgh);
  }

  const char* begin_;
  const char* next_;  // the first byte not hashed yet
  const char* end_;
  // The initial hash value H0..H7 = a..h.
  __m128i abef_ = _mm_set_epi32(0x6a09e667, static_cast<int>(0xbb67ae85), 0x510e527f, static_cast<int>(0x9b05688c));
  __m128i cdgh_ = _mm_set_epi32(0x3c6ef372, static_cast<int>(0xa54ff53a), 0x1f83d9ab, 0x5be0cd19);
};

#else

inline constexpr bool kSha256InStep = false;

class Sha256Stream {
 public:
  explicit Sha256Stream(std::string_view bytes) : bytes_(bytes) {}
  void advance_to(const char*) {}
  void catch_up_to(const char*) {}
  std::string finish() { return sha256_hex(bytes_); }

 private:
  std::string_view bytes_;
};

#endif

}  // namespace motionmill::io::detail
