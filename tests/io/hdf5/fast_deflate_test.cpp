// Level 1's own deflate encoder (io/hdf5/fast_deflate.h): every stream must inflate with
// zlib (what HDF5's deflate filter runs) and with libdeflate to the input, over inputs that
// reach each of its paths: empty and tiny inputs, 258-byte matches, the window's edge,
// stored blocks, blocks cut by the sequence limit and by segments, and literal statistics
// skewed enough that the optimal Huffman code is deeper than deflate allows.

#include <gtest/gtest.h>
#include <libdeflate.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <numeric>
#include <queue>
#include <random>
#include <thread>

#include "engine/kinematics/fk.h"
#include "io/bvh/bvh_reader.h"
#include "io/hdf5/chunk_codec.h"
#include "io/hdf5/fast_deflate.h"

namespace motionmill::io {
namespace {

std::vector<std::uint8_t> compress(std::span<const std::uint8_t> in, std::size_t segment) {
  std::vector<std::uint8_t> out(h5::fast_zlib_bound(in.size(), segment));
  out.resize(h5::fast_zlib_compress(in, segment, out.data()));
  return out;
}

// Inflates with zlib (exact size, nothing after the stream) and with libdeflate.
void expect_round_trip(std::span<const std::uint8_t> in, std::size_t segment,
                       const std::string& what) {
  const std::vector<std::uint8_t> z = compress(in, segment);
  ASSERT_LE(z.size() + 8, h5::fast_zlib_bound(in.size(), segment)) << what;
  std::vector<std::uint8_t> back(in.size() + 1, 0xAB);
  z_stream zs{};
  ASSERT_EQ(inflateInit(&zs), Z_OK);
  zs.next_in = const_cast<Bytef*>(z.data());
  zs.avail_in = static_cast<uInt>(z.size());
  zs.next_out = back.data();
  zs.avail_out = static_cast<uInt>(back.size());
  const int rc = inflate(&zs, Z_FINISH);
  const std::size_t consumed = z.size() - zs.avail_in;
  const std::size_t produced = back.size() - zs.avail_out;
  inflateEnd(&zs);
  ASSERT_EQ(rc, Z_STREAM_END) << what << ": " << (zs.msg ? zs.msg : "");
  EXPECT_EQ(consumed, z.size()) << what;
  ASSERT_EQ(produced, in.size()) << what;
  EXPECT_TRUE(std::equal(in.begin(), in.end(), back.begin())) << what;
  Result<std::vector<std::uint8_t>> lib = h5::inflate_bytes(z, in.size());
  ASSERT_TRUE(lib.ok()) << what << ": " << lib.status().to_string();
  EXPECT_TRUE(std::equal(in.begin(), in.end(), lib->begin())) << what;
}

std::vector<std::uint8_t> random_bytes(std::size_t n, std::uint64_t seed, unsigned alphabet = 256) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (std::uint8_t& b : v) b = static_cast<std::uint8_t>(rng() % alphabet);
  return v;
}

// A shuffled float32 chunk of smooth, motion-like values.
std::vector<std::uint8_t> shuffled_wave(std::size_t floats, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> noise(-1e-3f, 1e-3f);
  std::vector<float> v(floats);
  for (std::size_t i = 0; i < floats; ++i)
    v[i] = std::sin(0.01f * static_cast<float>(i)) + noise(rng);
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(v.data()),
                                          v.size() * 4);
  std::vector<std::uint8_t> out(raw.size());
  h5::shuffle_bytes(raw, 4, out);
  return out;
}

TEST(FastDeflate, EmptyAndTinyInputsRoundTrip) {
  expect_round_trip({}, 0, "empty");
  for (std::size_t n = 1; n <= 12; ++n) {
    expect_round_trip(random_bytes(n, n), 0, "random " + std::to_string(n));
    expect_round_trip(std::vector<std::uint8_t>(n, 7), 0, "constant " + std::to_string(n));
  }
}

TEST(FastDeflate, LongRunsUseFullLengthMatches) {
  const std::vector<std::uint8_t> zeros(1 << 20, 0);
  expect_round_trip(zeros, 0, "zeros");
  // 1 MiB of one byte is ~4064 matches of 258 bytes: a few KiB at most.
  EXPECT_LT(compress(zeros, 0).size(), 4096u);
  // Runs of every length around the 258 limit, separated by a changing byte.
  std::vector<std::uint8_t> runs;
  for (std::size_t len = 250; len <= 270; ++len) {
    runs.insert(runs.end(), len, 0x55);
    runs.push_back(static_cast<std::uint8_t>(len));
  }
  expect_round_trip(runs, 0, "runs");
}

TEST(FastDeflate, RepeatsAtTheWindowsEdge) {
  // 200 random bytes, zeros, and the same 200 bytes again `distance` after the first:
  // found as a match up to 32768 (deflate's largest distance), literals beyond it.
  const std::vector<std::uint8_t> head = random_bytes(200, 77);
  auto stream_size = [&](std::size_t distance) {
    std::vector<std::uint8_t> in(distance + head.size(), 0);
    std::copy(head.begin(), head.end(), in.begin());
    std::copy(head.begin(), head.end(), in.begin() + static_cast<std::ptrdiff_t>(distance));
    expect_round_trip(in, 0, "distance " + std::to_string(distance));
    return compress(in, 0).size();
  };
  const std::size_t inside = stream_size(32768);
  const std::size_t beyond = stream_size(32769);
  EXPECT_GT(beyond, inside + 100)
      << "at 32768 the repeat is one match, at 32769 it is 200 literals";
  EXPECT_LT(stream_size(32767), beyond - 100);
  // Random data repeated at a period of 1000: all but the first copy are matches.
  const std::vector<std::uint8_t> block = random_bytes(1000, 2);
  std::vector<std::uint8_t> repeated;
  for (int r = 0; r < 50; ++r) repeated.insert(repeated.end(), block.begin(), block.end());
  expect_round_trip(repeated, 0, "period 1000");
  EXPECT_LT(compress(repeated, 0).size(), 2 * block.size());
}

TEST(FastDeflate, IncompressibleBytesAreStoredWithinTheStoredBound) {
  const std::vector<std::uint8_t> in = random_bytes((1u << 20) + 7, 23);
  expect_round_trip(in, 0, "random");
  const std::size_t stored_bound = in.size() + 5 * (in.size() / 65535 + 1) + 6;
  EXPECT_LE(compress(in, 0).size(), stored_bound);
  // Tiny segments: each is its own (stored) block, and the bound still holds.
  const std::vector<std::uint8_t> small = random_bytes(1000, 5);
  for (const std::size_t segment : {std::size_t{1}, std::size_t{3}, std::size_t{7}})
    expect_round_trip(small, segment, "segment " + std::to_string(segment));
}

TEST(FastDeflate, ManyShortMatchesFillSeveralBlocks) {
  // Random 4-byte words from a set of 16: a match every few bytes, far more sequences
  // than one block holds.
  std::mt19937_64 rng(9);
  std::array<std::uint32_t, 16> words{};
  for (std::uint32_t& w : words) w = static_cast<std::uint32_t>(rng());
  std::vector<std::uint8_t> in(4u << 20);
  for (std::size_t i = 0; i < in.size(); i += 4) {
    const std::uint32_t w = words[rng() % 16];
    std::memcpy(in.data() + i, &w, 4);
  }
  expect_round_trip(in, 0, "words");
  EXPECT_LT(compress(in, 0).size(), in.size() / 2);
}

TEST(FastDeflate, RandomMixturesOfRunsRepeatsAndNoiseRoundTrip) {
  // 300 inputs stitched from pieces of noise, runs, small alphabets and copies of earlier
  // bytes at random distances (some beyond the window), with random segment sizes.
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> in;
    const std::size_t target = rng() % 200000;
    while (in.size() < target) {
      const std::size_t len = 1 + rng() % 3000;
      switch (rng() % 4) {
        case 0:
          for (std::size_t i = 0; i < len; ++i) in.push_back(static_cast<std::uint8_t>(rng()));
          break;
        case 1:
          in.insert(in.end(), len, static_cast<std::uint8_t>(rng()));
          break;
        case 2:
          for (std::size_t i = 0; i < len; ++i) in.push_back(static_cast<std::uint8_t>(rng() % 3));
          break;
        default:
          if (in.empty()) break;
          const std::size_t distance = 1 + rng() % std::min<std::size_t>(in.size(), 40000);
          for (std::size_t i = 0; i < len; ++i) in.push_back(in[in.size() - distance]);
      }
    }
    const std::size_t segment = (rng() % 3 == 0) ? 0 : 1 + rng() % 70000;
    expect_round_trip(in, segment, "trial " + std::to_string(trial));
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(FastDeflate, SegmentsOfAShuffledChunkRoundTrip) {
  const std::vector<std::uint8_t> chunk = shuffled_wave(1024 * 31 * 4, 3);
  const std::size_t plane = chunk.size() / 4;
  for (const std::size_t segment :
       {std::size_t{0}, plane, plane + 1, std::size_t{1000}, chunk.size() * 2})
    expect_round_trip(chunk, segment, "segment " + std::to_string(segment));
}

TEST(FastDeflate, SkewedLiteralsNeedLengthLimitedCodes) {
  // Byte values 0..24 occur fib(1)..fib(25) times, each next to a random byte of 25..255
  // (so few 4-byte strings repeat and the counts reach the literal code): the optimal
  // code for them is over 15 bits deep, deeper than deflate allows, and a stream with
  // such a code would not inflate.
  std::vector<std::uint8_t> skewed;
  std::uint32_t a = 1, b = 1;
  for (int sym = 0; sym < 25; ++sym) {
    skewed.insert(skewed.end(), a, static_cast<std::uint8_t>(sym));
    const std::uint32_t c = a + b;
    a = b;
    b = c;
  }
  std::mt19937_64 rng(4);
  std::shuffle(skewed.begin(), skewed.end(), rng);
  std::vector<std::uint8_t> in;
  for (const std::uint8_t s : skewed) {
    in.push_back(s);
    in.push_back(static_cast<std::uint8_t>(25 + rng() % 231));
  }
  expect_round_trip(in, 0, "fibonacci");
}

std::uint64_t code_cost(std::span<const std::uint32_t> freq, std::span<const std::uint8_t> lens) {
  std::uint64_t cost = 0;
  for (std::size_t s = 0; s < freq.size(); ++s) cost += std::uint64_t{freq[s]} * lens[s];
  return cost;
}

// Sum of 2^-len over the used symbols, as a numerator over 2^max_len: == 2^max_len for a
// complete prefix code.
std::uint64_t kraft_sum(std::span<const std::uint8_t> lens, int max_len) {
  std::uint64_t sum = 0;
  for (const std::uint8_t l : lens)
    if (l != 0) sum += std::uint64_t{1} << (max_len - l);
  return sum;
}

TEST(FastDeflate, HuffmanLengthsAreOptimalWhenShallowAndCompleteWhenLimited) {
  std::array<std::uint8_t, 5> lens{};
  const std::array<std::uint32_t, 5> freq = {1, 0, 1, 2, 4};
  h5::detail::huffman_code_lengths(freq, 15, lens);
  EXPECT_EQ(lens, (std::array<std::uint8_t, 5>{3, 0, 3, 2, 1}));

  // Random counts within a factor of 10 (the optimal code is < 15 deep): the cost equals
  // the optimal one (the sum of the merged weights of any Huffman construction) and the
  // code is complete.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<std::uint32_t> f(286);
    for (std::uint32_t& x : f)
      x = (rng() % 4 == 0) ? 0 : static_cast<std::uint32_t>(rng() % 900 + 100);
    f[0] = f[1] = 100;
    std::vector<std::uint8_t> l(f.size());
    h5::detail::huffman_code_lengths(f, 15, l);
    std::priority_queue<std::uint64_t, std::vector<std::uint64_t>, std::greater<>> q;
    for (const std::uint32_t x : f)
      if (x != 0) q.push(x);
    std::uint64_t optimal = 0;
    while (q.size() > 1) {
      const std::uint64_t x = q.top();
      q.pop();
      const std::uint64_t y = q.top();
      q.pop();
      optimal += x + y;
      q.push(x + y);
    }
    EXPECT_EQ(code_cost(f, l), optimal) << trial;
    EXPECT_EQ(kraft_sum(l, 15), std::uint64_t{1} << 15) << trial;
    for (std::size_t s = 0; s < f.size(); ++s) EXPECT_EQ(l[s] == 0, f[s] == 0) << trial << " " << s;
  }

  // Fibonacci counts, 30 symbols: optimal depth 29; limited to 15 and to 7 (the
  // code-length code's limit, with 19 symbols), still complete.
  std::vector<std::uint32_t> fib(30);
  fib[0] = fib[1] = 1;
  for (std::size_t i = 2; i < fib.size(); ++i) fib[i] = fib[i - 1] + fib[i - 2];
  for (const auto& [count, max_len] : {std::pair{30, 15}, std::pair{19, 7}}) {
    const std::span<const std::uint32_t> f(fib.data(), static_cast<std::size_t>(count));
    std::vector<std::uint8_t> l(f.size());
    h5::detail::huffman_code_lengths(f, max_len, l);
    EXPECT_LE(*std::max_element(l.begin(), l.end()), max_len);
    EXPECT_EQ(kraft_sum(l, max_len), std::uint64_t{1} << max_len) << max_len;
    EXPECT_EQ(std::count(l.begin(), l.end(), 0), 0);
  }
}

TEST(FastDeflate, OutputDependsOnlyOnTheInput) {
  const std::vector<std::uint8_t> chunk = shuffled_wave(1024 * 31 * 3, 8);
  const std::size_t plane = chunk.size() / 4;
  const std::vector<std::uint8_t> first = compress(chunk, plane);
  // After other work on this thread (its scratch reused), and on a fresh thread.
  (void)compress(random_bytes(300000, 1), 0);
  (void)compress(std::vector<std::uint8_t>(100000, 3), 17);
  EXPECT_EQ(compress(chunk, plane), first);
  std::vector<std::uint8_t> other;
  std::thread([&] { other = compress(chunk, plane); }).join();
  EXPECT_EQ(other, first);
}

TEST(FastDeflate, CompressesArchiveLikeChunksAboutAsWellAsLibdeflateLevel1) {
  // A quality check, not a timing: level 1 trades a little size for speed, not more.
  const std::vector<std::uint8_t> chunk = shuffled_wave(1024 * 31 * 4, 21);
  const std::size_t ours = compress(chunk, chunk.size() / 4).size();
  libdeflate_compressor* c = libdeflate_alloc_compressor(1);
  ASSERT_NE(c, nullptr);
  std::vector<std::uint8_t> out(libdeflate_zlib_compress_bound(c, chunk.size()));
  const std::size_t theirs =
      libdeflate_zlib_compress(c, chunk.data(), chunk.size(), out.data(), out.size());
  libdeflate_free_compressor(c);
  ASSERT_GT(theirs, 0u);
  EXPECT_LT(static_cast<double>(ours), 1.03 * static_cast<double>(theirs))
      << ours << " vs " << theirs;
}

// Real motion: the chunks the writer makes of shipped clips (local rotations and positions,
// 1024 frames each, float32, shuffled) must decode to the same floats, and level 1 must stay
// within 3% of libdeflate level 1's size on them.
TEST(FastDeflate, ShippedClipsChunksRoundTripAndCompressLikeLibdeflate) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(1);
  ASSERT_NE(c, nullptr);
  std::size_t ours_total = 0, theirs_total = 0;
  for (const char* name : {"cmu_12_01_walk_cgspeed.bvh", "rokoko60_jesse_dance_yxz_100fps.bvh",
                           "meta27_rom_5yr_old_5130f_long.bvh",
                           "nonstd_cmu_asf_bassai_6116f_worldpos_noendsite.bvh"}) {
    Result<BvhData> bvh = read_bvh(std::string(MOTIONMILL_SOURCE_DIR) + "/tests/data/bvh/" + name);
    ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
    const Poses poses = compute_poses(bvh->skeleton, bvh->motion);
    const auto joints = static_cast<std::size_t>(bvh->skeleton.num_joints());
    const long long frames = bvh->motion.num_frames();
    for (long long first = 0; first < frames; first += 1024) {
      const auto rows = static_cast<std::size_t>(std::min<long long>(1024, frames - first));
      std::vector<float> rotations(1024 * joints * 4, 0.0f), positions(1024 * joints * 3, 0.0f);
      for (std::size_t i = 0; i < rows * joints; ++i) {
        const std::size_t k = static_cast<std::size_t>(first) * joints + i;
        const Quat& q = bvh->motion.local_rotations[k];
        const Vec3& x = poses.positions[k];
        for (int d = 0; d < 4; ++d)
          rotations[4 * i + static_cast<std::size_t>(d)] =
              static_cast<float>(d == 0 ? q.w() : q.vec()[d - 1]);
        for (int d = 0; d < 3; ++d)
          positions[3 * i + static_cast<std::size_t>(d)] = static_cast<float>(x[d]);
      }
      for (const std::vector<float>* values : {&rotations, &positions}) {
        const std::string what = std::string(name) + " frame " + std::to_string(first);
        Result<std::vector<std::uint8_t>> z = h5::encode_f32_chunk(*values, 1);
        ASSERT_TRUE(z.ok()) << z.status().to_string();
        const std::size_t bytes = values->size() * 4;
        Result<std::vector<std::uint8_t>> shuffled = h5::inflate_bytes(*z, bytes);
        ASSERT_TRUE(shuffled.ok()) << what << ": " << shuffled.status().to_string();
        std::vector<float> back(values->size());
        h5::unshuffle_bytes(*shuffled, 4,
                            std::span(reinterpret_cast<std::uint8_t*>(back.data()), bytes));
        ASSERT_EQ(std::memcmp(back.data(), values->data(), bytes), 0) << what;
        std::vector<std::uint8_t> out(libdeflate_zlib_compress_bound(c, bytes));
        const std::size_t theirs =
            libdeflate_zlib_compress(c, shuffled->data(), bytes, out.data(), out.size());
        ASSERT_GT(theirs, 0u);
        ours_total += z->size();
        theirs_total += theirs;
      }
    }
  }
  libdeflate_free_compressor(c);
  EXPECT_LT(static_cast<double>(ours_total), 1.03 * static_cast<double>(theirs_total))
      << ours_total << " vs " << theirs_total;
}

}  // namespace
}  // namespace motionmill::io
