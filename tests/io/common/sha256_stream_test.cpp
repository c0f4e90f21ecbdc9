// The SHA-256 the BVH reader computes in step with its parse (io/common/sha256_stream.h)
// against OpenSSL's (sha256_hex, checked on FIPS 180 vectors in sha256_test.cpp): every
// length across the padding boundaries, fed block by block at uneven points, and on the
// parser's own path for real files, serial and parallel.
#include "io/common/sha256_stream.h"

#include <gtest/gtest.h>

#include <climits>
#include <cstring>
#include <random>
#include <string>

#include "io/bvh/bvh_reader.h"
#include "io/common/text_file.h"
#include "io/common/sha256.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

std::string random_bytes(size_t n, std::mt19937& rng) {
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

template <typename V>
bool same_bytes(const V& a, const V& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(typename V::value_type)) == 0);
}

// Built without the SHA extensions the stream is OpenSSL's over the whole string, and these
// tests would compare OpenSSL with itself: they skip and say so.
#define SKIP_WITHOUT_OWN_HASH()                                                                    \
  if (!detail::kSha256InStep) GTEST_SKIP() << "built without SHA extensions: the stream is OpenSSL's"

TEST(Sha256Stream, KnownDigests) {
  SKIP_WITHOUT_OWN_HASH();
  EXPECT_EQ(detail::Sha256Stream("").finish(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(detail::Sha256Stream("abc").finish(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  detail::Sha256Stream s(two_blocks);
  s.advance_to(two_blocks.data() + two_blocks.size());
  EXPECT_EQ(s.finish(), "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

// Every length from 0 to 300 (the tail of 0..63 bytes, one or two padding blocks), fed as
// a reader feeds it: advance_to at random points, some never reaching the end.
TEST(Sha256Stream, MatchesOpenSslAtEveryLengthAndFeedPattern) {
  SKIP_WITHOUT_OWN_HASH();
  std::mt19937 rng(7);
  for (size_t n = 0; n <= 300; ++n) {
    SCOPED_TRACE(n);
    const std::string bytes = random_bytes(n, rng);
    detail::Sha256Stream s(bytes);
    for (size_t at = 0; at < n; at += rng() % 40) s.advance_to(bytes.data() + at);
    EXPECT_EQ(s.finish(), sha256_hex(bytes));
  }
  const std::string big = random_bytes(3 << 20, rng);
  detail::Sha256Stream s(big);
  s.catch_up_to(big.data() + (1 << 20) + 13);
  for (size_t at = 1 << 20; at < big.size(); at += 61) s.advance_to(big.data() + at);
  EXPECT_EQ(s.finish(), sha256_hex(big));
}

// BvhReadOptions::hash_sha256 on real files: the digest of the whole text (header, rows and
// anything after them), the same motion bits as without it, on the serial path and on the
// parallel one (which hashes beside the parse).
TEST(Sha256Stream, TheBvhReaderHashesTheWholeFileOnBothPaths) {
  for (const char* name : {"cmu_12_01_walk_cgspeed.bvh", "edge_pybvh_test2_crlf_yxz_space_indent.bvh",
                           "rokoko60_jesse_dance_yxz_100fps.bvh"}) {
    SCOPED_TRACE(name);
    const std::string path = test::data_path(std::string("bvh/") + name);
    Result<LargeVector<char>> file = read_file_bytes(path);
    ASSERT_TRUE(file.ok());
    const std::string text(file->data(), file->size());
    const std::string want = sha256_hex(text);
    BvhReadOptions plain;
    Result<BvhData> unhashed = parse_bvh(text, path, plain);
    ASSERT_TRUE(unhashed.ok()) << unhashed.status().to_string();
    EXPECT_TRUE(unhashed->sha256.empty());
    for (const long long min_bytes : {LLONG_MAX, 0LL}) {
      SCOPED_TRACE(min_bytes);
      BvhReadOptions hashed;
      hashed.hash_sha256 = true;
      hashed.parallel_min_bytes = min_bytes;
      Result<BvhData> got = parse_bvh(text, path, hashed);
      ASSERT_TRUE(got.ok()) << got.status().to_string();
      EXPECT_EQ(got->sha256, want);
      EXPECT_TRUE(same_bytes(got->motion.local_rotations, unhashed->motion.local_rotations));
      EXPECT_TRUE(same_bytes(got->motion.root_translations, unhashed->motion.root_translations));
    }
    // Lone CR line ends: the parallel path hands the rows back to the serial one, with
    // the digest it already has.
    std::string cr = text;
    for (char& c : cr)
      if (c == '\n') c = '\r';
    for (const long long min_bytes : {LLONG_MAX, 0LL}) {
      BvhReadOptions hashed;
      hashed.hash_sha256 = true;
      hashed.parallel_min_bytes = min_bytes;
      Result<BvhData> got = parse_bvh(cr, path, hashed);
      ASSERT_TRUE(got.ok()) << got.status().to_string();
      EXPECT_EQ(got->sha256, sha256_hex(cr));
      EXPECT_TRUE(same_bytes(got->motion.local_rotations, unhashed->motion.local_rotations));
    }
    // Trailing text after the rows is part of the file, so part of the digest.
    const std::string longer = text + "\n\n";
    BvhReadOptions hashed;
    hashed.hash_sha256 = true;
    Result<BvhData> got = parse_bvh(longer, path, hashed);
    ASSERT_TRUE(got.ok()) << got.status().to_string();
    EXPECT_EQ(got->sha256, sha256_hex(longer));
  }
}

}  // namespace
}  // namespace motionmill::io
