// Parallel chunk compression (issue 7): our shuffle + deflate (level 1: fast_deflate, 2-9:
// libdeflate) must give chunks that HDF5's standard filters (zlib inflate) undo to the same
// values, the datasets must declare those filters, and the stored bytes must not depend on
// the thread count.

#include <gtest/gtest.h>
#include <hdf5.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <thread>

#include "io/hdf5/archive_writer.h"
#include "io/hdf5/chunk_codec.h"
#include "io/hdf5/h5_io.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

std::vector<std::uint8_t> iota_bytes(size_t n) {
  std::vector<std::uint8_t> v(n);
  std::iota(v.begin(), v.end(), std::uint8_t{0});
  return v;
}

// Smooth, motion-like floats (so deflate has something to find) with a random tail.
std::vector<float> wave(size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> noise(-1e-3f, 1e-3f);
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = std::sin(0.01f * static_cast<float>(i)) + noise(rng);
  return v;
}

TEST(ChunkCodec, ShuffleGroupsByteKKnownAnswer) {
  const std::vector<std::uint8_t> in = iota_bytes(12);
  std::vector<std::uint8_t> out(12);
  h5::shuffle_bytes(in, 4, out);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11}));
  std::vector<std::uint8_t> back(12);
  h5::unshuffle_bytes(out, 4, back);
  EXPECT_EQ(back, in);
}

TEST(ChunkCodec, ShuffleCopiesATrailingPartialElement) {
  const std::vector<std::uint8_t> in = iota_bytes(10);  // 2 elements of 4 + 2 bytes
  std::vector<std::uint8_t> out(10);
  h5::shuffle_bytes(in, 4, out);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{0, 4, 1, 5, 2, 6, 3, 7, 8, 9}));
  std::vector<std::uint8_t> back(10);
  h5::unshuffle_bytes(out, 4, back);
  EXPECT_EQ(back, in);
  // One element: nothing to interleave.
  const std::vector<std::uint8_t> one = iota_bytes(4);
  std::vector<std::uint8_t> one_out(4);
  h5::shuffle_bytes(one, 4, one_out);
  EXPECT_EQ(one_out, one);
}

TEST(ChunkCodec, DeflateRoundTripsAndRejectsBadLevels) {
  const std::vector<float> values = wave(5000, 3);
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * 4);
  for (const int level : {1, 4, 9}) {
    Result<std::vector<std::uint8_t>> z = h5::deflate_bytes(raw, level);
    ASSERT_TRUE(z.ok()) << z.status().to_string();
    EXPECT_LT(z->size(), raw.size()) << level;
    EXPECT_EQ(((*z)[0] << 8 | (*z)[1]) % 31, 0) << "zlib header check bits";
    Result<std::vector<std::uint8_t>> back = h5::inflate_bytes(*z, raw.size());
    ASSERT_TRUE(back.ok()) << back.status().to_string();
    EXPECT_TRUE(std::equal(back->begin(), back->end(), raw.begin(), raw.end()));
    EXPECT_FALSE(h5::inflate_bytes(*z, raw.size() - 1).ok()) << "size mismatch must be reported";
  }
  for (const int level : {0, 10, -1}) {
    Result<std::vector<std::uint8_t>> z = h5::deflate_bytes(raw, level);
    ASSERT_FALSE(z.ok());
    EXPECT_EQ(z.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(z.status().message().find("level"), std::string::npos) << z.status().message();
  }
  const std::vector<std::uint8_t> garbage = iota_bytes(64);
  EXPECT_EQ(h5::inflate_bytes(garbage, 100).status().code(), ErrorCode::kBadStructure);
}

// Reads every chunk of a dataset as stored (filter mask and bytes).
struct RawChunk {
  std::uint32_t mask = 0;
  std::vector<std::uint8_t> bytes;
};
std::vector<RawChunk> read_raw_chunks(hid_t ds, hsize_t frames, hsize_t rows, int rank) {
  std::vector<RawChunk> out;
  for (hsize_t first = 0; first < frames; first += rows) {
    std::vector<hsize_t> offset(static_cast<size_t>(rank), 0);
    offset[0] = first;
    hsize_t size = 0;
    EXPECT_GE(H5Dget_chunk_storage_size(ds, offset.data(), &size), 0);
    RawChunk c;
    c.bytes.resize(size);
    EXPECT_GE(H5Dread_chunk(ds, H5P_DEFAULT, offset.data(), &c.mask, c.bytes.data()), 0);
    out.push_back(std::move(c));
  }
  return out;
}

// Undoes "shuffle, then deflate" of one stored float32 chunk with zlib's own uncompress()
// (what HDF5's deflate filter calls), so this check does not use our decoder.
std::vector<float> zlib_decode_f32_chunk(const std::vector<std::uint8_t>& stored, size_t values) {
  std::vector<std::uint8_t> shuffled(values * 4);
  uLongf size = static_cast<uLongf>(shuffled.size());
  EXPECT_EQ(uncompress(shuffled.data(), &size, stored.data(), static_cast<uLong>(stored.size())), Z_OK);
  EXPECT_EQ(size, shuffled.size());
  std::vector<std::uint8_t> raw(shuffled.size());
  h5::unshuffle_bytes(shuffled, 4, raw);
  std::vector<float> out(values);
  std::memcpy(out.data(), raw.data(), raw.size());
  return out;
}

TEST(ChunkCodec, OurChunksDecodeThroughHdf5sFilterPipelineToTheSameValuesAsItsOwn) {
  ScratchDir dir;
  const std::string path = dir.path("pipe.h5");
  constexpr hsize_t kRows = 1000, kCols = 12, kChunkRows = 256;
  const std::vector<float> values = wave(kRows * kCols, 9);
  H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Kind::kFile);
  ASSERT_TRUE(file.valid());
  const hsize_t dims[2] = {kRows, kCols};
  const hsize_t chunk[2] = {kChunkRows, kCols};
  H5Handle space(H5Screate_simple(2, dims, nullptr), H5Kind::kDataspace);
  H5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Kind::kPlist);
  ASSERT_GE(H5Pset_chunk(dcpl.get(), 2, chunk), 0);
  ASSERT_GE(H5Pset_shuffle(dcpl.get()), 0);
  ASSERT_GE(H5Pset_deflate(dcpl.get(), 1), 0);
  // "hdf5": written by HDF5's own filters (zlib); "ours": our chunks through H5Dwrite_chunk.
  H5Handle theirs(H5Dcreate2(file.get(), "hdf5", H5T_IEEE_F32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                  H5Kind::kDataset);
  ASSERT_GE(H5Dwrite(theirs.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  H5Handle ours(H5Dcreate2(file.get(), "ours", H5T_IEEE_F32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                H5Kind::kDataset);
  std::vector<std::vector<float>> padded_chunks;
  for (hsize_t first = 0; first < kRows; first += kChunkRows) {
    std::vector<float> padded(kChunkRows * kCols, 0.0f);  // the last chunk is an edge chunk
    const hsize_t n = std::min(kChunkRows, kRows - first) * kCols;
    std::copy_n(values.begin() + static_cast<long>(first * kCols), n, padded.begin());
    Result<std::vector<std::uint8_t>> z = h5::encode_f32_chunk(padded, 1);
    ASSERT_TRUE(z.ok()) << z.status().to_string();
    const hsize_t offset[2] = {first, 0};
    ASSERT_GE(H5Dwrite_chunk(ours.get(), H5P_DEFAULT, 0, offset, z->size(), z->data()), 0);
    padded_chunks.push_back(std::move(padded));
  }
  ours.reset();
  theirs.reset();
  file.reset();
  // Reopened, so the values come from the file through HDF5's shuffle + deflate filters.
  H5Handle reread(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
  ASSERT_TRUE(reread.valid());
  H5Handle ds_ours(H5Dopen2(reread.get(), "ours", H5P_DEFAULT), H5Kind::kDataset);
  H5Handle ds_theirs(H5Dopen2(reread.get(), "hdf5", H5P_DEFAULT), H5Kind::kDataset);
  std::vector<float> back(values.size(), -7.0f), back_theirs(values.size(), -9.0f);
  ASSERT_GE(H5Dread(ds_ours.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
  ASSERT_GE(H5Dread(ds_theirs.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back_theirs.data()), 0);
  EXPECT_EQ(back, values);
  EXPECT_EQ(back_theirs, values);
  // Chunk by chunk: libdeflate's stream is not zlib's (so the bytes differ), but both
  // decode with zlib's uncompress and with our inflate_bytes to the padded chunk.
  const std::vector<RawChunk> a = read_raw_chunks(ds_theirs.get(), kRows, kChunkRows, 2);
  const std::vector<RawChunk> b = read_raw_chunks(ds_ours.get(), kRows, kChunkRows, 2);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b[i].mask, 0u) << i;
    EXPECT_EQ(a[i].mask, 0u) << i;
    EXPECT_EQ(zlib_decode_f32_chunk(b[i].bytes, kChunkRows * kCols), padded_chunks[i]) << "ours, chunk " << i;
    EXPECT_EQ(zlib_decode_f32_chunk(a[i].bytes, kChunkRows * kCols), padded_chunks[i]) << "hdf5, chunk " << i;
    Result<std::vector<std::uint8_t>> shuffled = h5::inflate_bytes(a[i].bytes, kChunkRows * kCols * 4);
    ASSERT_TRUE(shuffled.ok()) << "our inflate of zlib's chunk " << i << ": " << shuffled.status().to_string();
    std::vector<std::uint8_t> raw(shuffled->size());
    h5::unshuffle_bytes(*shuffled, 4, raw);
    EXPECT_EQ(std::memcmp(raw.data(), padded_chunks[i].data(), raw.size()), 0) << "chunk " << i;
  }
}

// Level 0 writes its chunks with H5Dwrite_chunk too (no chunk cache): the dataset must
// read back through H5Dread, have no filters, and store each chunk (the edge one padded
// with zeros, the fill value) as the raw floats of its rows.
TEST(ChunkCodec, UncompressedChunksAreTheRawRowsAndReadBackThroughHdf5) {
  ScratchDir dir;
  const std::string path = dir.path("raw.h5");
  constexpr hsize_t kRows = 2500, kCols = 7;  // 1024-row chunks: 2 full + an edge of 452 rows
  const std::vector<float> values = wave(kRows * kCols, 21);
  {
    H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Kind::kFile);
    ASSERT_TRUE(file.valid());
    const hsize_t dims[2] = {kRows, kCols};
    const Status st = h5::write_f32(file.get(), "raw", dims, values.data(), 0, {path, "/raw"});
    ASSERT_TRUE(st.ok()) << st.to_string();
  }
  H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
  H5Handle ds(H5Dopen2(file.get(), "raw", H5P_DEFAULT), H5Kind::kDataset);
  ASSERT_TRUE(ds.valid());
  std::vector<float> back(values.size(), -7.0f);
  ASSERT_GE(H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
  EXPECT_EQ(back, values);
  H5Handle dcpl(H5Dget_create_plist(ds.get()), H5Kind::kPlist);
  EXPECT_EQ(H5Pget_nfilters(dcpl.get()), 0);
  hsize_t chunk[2] = {};
  ASSERT_EQ(H5Pget_chunk(dcpl.get(), 2, chunk), 2);
  EXPECT_EQ(chunk[0], 1024u);
  EXPECT_EQ(chunk[1], kCols);
  const std::vector<RawChunk> raw = read_raw_chunks(ds.get(), kRows, 1024, 2);
  ASSERT_EQ(raw.size(), 3u);
  for (size_t i = 0; i < raw.size(); ++i) {
    std::vector<float> expected(1024 * kCols, 0.0f);
    const size_t first = i * 1024 * kCols;
    std::copy(values.begin() + static_cast<long>(first),
              values.begin() + static_cast<long>(std::min(values.size(), first + expected.size())), expected.begin());
    ASSERT_EQ(raw[i].bytes.size(), expected.size() * 4) << i;
    EXPECT_EQ(std::memcmp(raw[i].bytes.data(), expected.data(), raw[i].bytes.size()), 0) << "chunk " << i;
  }
}

TEST(ChunkCodec, OurStreamInflatesWithZlibUncompressAtEveryLevel) {
  const std::vector<float> values = wave(64 * 1024, 17);
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * 4);
  for (int level = 1; level <= 9; ++level) {
    Result<std::vector<std::uint8_t>> z = h5::deflate_bytes(raw, level);
    ASSERT_TRUE(z.ok()) << z.status().to_string();
    std::vector<std::uint8_t> back(raw.size() + 16, 0xAB);
    uLongf size = static_cast<uLongf>(back.size());
    ASSERT_EQ(uncompress(back.data(), &size, z->data(), static_cast<uLong>(z->size())), Z_OK) << level;
    ASSERT_EQ(size, raw.size()) << level;
    EXPECT_TRUE(std::equal(raw.begin(), raw.end(), back.begin())) << level;
  }
  // And the empty input (a valid, empty zlib stream).
  Result<std::vector<std::uint8_t>> empty = h5::deflate_bytes({}, 1);
  ASSERT_TRUE(empty.ok()) << empty.status().to_string();
  std::uint8_t sink = 0;
  uLongf size = 1;
  EXPECT_EQ(uncompress(&sink, &size, empty->data(), static_cast<uLong>(empty->size())), Z_OK);
  EXPECT_EQ(size, 0u);
  Result<std::vector<std::uint8_t>> back = h5::inflate_bytes(*empty, 0);
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_TRUE(back->empty());
}

// Random bytes do not compress: every level must fall back to (nearly) stored data, still a
// stream zlib inflates: within the stored-block bound (5 bytes per 65535 plus the zlib
// header and Adler-32) and the few bytes more that libdeflate's own block split costs.
TEST(ChunkCodec, IncompressibleBytesStayWithinTheStoredBlockBoundAtEveryLevel) {
  std::mt19937_64 rng(23);
  std::vector<std::uint8_t> raw((1u << 20) + 7);
  for (std::uint8_t& b : raw) b = static_cast<std::uint8_t>(rng() >> 56);
  for (const int level : {1, 2, 9}) {
    Result<std::vector<std::uint8_t>> z = h5::deflate_bytes(raw, level);
    ASSERT_TRUE(z.ok()) << z.status().to_string();
    const size_t stored_bound = raw.size() + 5 * (raw.size() / 65535 + 1) + 6;
    EXPECT_LE(z->size(), stored_bound + raw.size() / 1000) << level;
    std::vector<std::uint8_t> back(raw.size());
    uLongf size = static_cast<uLongf>(back.size());
    ASSERT_EQ(uncompress(back.data(), &size, z->data(), static_cast<uLong>(z->size())), Z_OK) << level;
    EXPECT_EQ(back, raw) << level;
  }
}

TEST(ChunkCodec, InflateReportsCorruptAndWrongSizeStreams) {
  const std::vector<float> values = wave(4096, 5);
  const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(values.data()),
                                          values.size() * 4);
  Result<std::vector<std::uint8_t>> z = h5::deflate_bytes(raw, 6);
  ASSERT_TRUE(z.ok());
  // Longer and shorter than expected: both named with the sizes.
  Result<std::vector<std::uint8_t>> longer = h5::inflate_bytes(*z, raw.size() - 1);
  ASSERT_EQ(longer.status().code(), ErrorCode::kBadStructure);
  EXPECT_NE(longer.status().message().find("more than " + std::to_string(raw.size() - 1)), std::string::npos)
      << longer.status().message();
  Result<std::vector<std::uint8_t>> shorter = h5::inflate_bytes(*z, raw.size() + 1);
  ASSERT_EQ(shorter.status().code(), ErrorCode::kBadStructure);
  EXPECT_NE(shorter.status().message().find("decodes to " + std::to_string(raw.size()) + " bytes, expected " +
                                            std::to_string(raw.size() + 1)),
            std::string::npos)
      << shorter.status().message();
  // A flipped bit in the Adler-32 trailer, and a truncated stream.
  std::vector<std::uint8_t> bad_sum = *z;
  bad_sum.back() ^= 0x01;
  EXPECT_EQ(h5::inflate_bytes(bad_sum, raw.size()).status().code(), ErrorCode::kBadStructure);
  const std::vector<std::uint8_t> cut(z->begin(), z->begin() + static_cast<long>(z->size() / 2));
  EXPECT_EQ(h5::inflate_bytes(cut, raw.size()).status().code(), ErrorCode::kBadStructure);
  EXPECT_EQ(h5::inflate_bytes({}, raw.size()).status().code(), ErrorCode::kBadStructure);
}

// The compressors are reused per thread: a chunk's bytes must not depend on what that
// thread compressed before, nor on which thread compresses it.
TEST(ChunkCodec, ReusedThreadCompressorGivesTheSameBytesAsAFreshThread) {
  const std::vector<float> a = wave(256 * 31 * 4, 1), b = wave(100 * 3, 2);
  for (const int level : {1, 4, 9}) {
    Result<std::vector<std::uint8_t>> first = h5::encode_f32_chunk(a, level);
    ASSERT_TRUE(first.ok());
    ASSERT_TRUE(h5::encode_f32_chunk(b, level).ok());
    Result<std::vector<std::uint8_t>> again = h5::encode_f32_chunk(a, level);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(*again, *first) << level;
    Result<std::vector<std::uint8_t>> fresh = Status(ErrorCode::kInternal, "not run");
    std::thread t([&] { fresh = h5::encode_f32_chunk(a, level); });
    t.join();
    ASSERT_TRUE(fresh.ok()) << fresh.status().to_string();
    EXPECT_EQ(*fresh, *first) << level;
  }
}

// Writes one clip of `frames` frames (3 chunks of 1024 rows, the last one partial).
void write_archive(const std::string& path, int level, const ClipRecord& clip, const Skeleton& skeleton) {
  ArchiveOptions options;
  options.compression = level;
  Result<ArchiveWriter> w = ArchiveWriter::create(path, options);
  ASSERT_TRUE(w.ok()) << w.status().to_string();
  ASSERT_TRUE(w->write_skeleton("target", skeleton).ok());
  const Status s = w->write_clip(clip);
  ASSERT_TRUE(s.ok()) << s.to_string();
  ASSERT_TRUE(w->close().ok());
}

std::vector<float> read_plain(hid_t file, const std::string& name, std::vector<hsize_t>* dims) {
  H5Handle ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Kind::kDataset);
  EXPECT_TRUE(ds.valid()) << name;
  H5Handle space(H5Dget_space(ds.get()), H5Kind::kDataspace);
  dims->assign(static_cast<size_t>(H5Sget_simple_extent_ndims(space.get())), 0);
  H5Sget_simple_extent_dims(space.get(), dims->data(), nullptr);
  std::vector<float> v(static_cast<size_t>(H5Sget_simple_extent_npoints(space.get())));
  EXPECT_GE(H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  return v;
}

TEST(ChunkCodec, ArchiveReadThroughPlainHdf5EqualsInputAndDeclaresShuffleDeflate) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  constexpr long long kFrames = 2500;
  const ClipRecord clip = make_full_clip("walk", skeleton, 21, kFrames);
  const auto nj = static_cast<size_t>(skeleton.num_joints());
  for (const int level : {1, 6}) {
    const std::string path = dir.path("lib" + std::to_string(level) + ".h5");
    write_archive(path, level, clip, skeleton);
    H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
    ASSERT_TRUE(file.valid());
    std::vector<hsize_t> dims;
    const std::vector<float> rot = read_plain(file.get(), "clips/walk/local_rotations", &dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{kFrames, nj, 4}));
    for (size_t i = 0; i < clip.motion.local_rotations.size(); ++i) {
      const Quat& q = clip.motion.local_rotations[i];
      ASSERT_EQ(rot[4 * i + 0], static_cast<float>(q.w())) << i;
      ASSERT_EQ(rot[4 * i + 1], static_cast<float>(q.x())) << i;
      ASSERT_EQ(rot[4 * i + 2], static_cast<float>(q.y())) << i;
      ASSERT_EQ(rot[4 * i + 3], static_cast<float>(q.z())) << i;
    }
    const std::vector<float> pos = read_plain(file.get(), "clips/walk/positions", &dims);
    ASSERT_EQ(pos.size(), clip.positions.size() * 3);
    for (size_t i = 0; i < clip.positions.size(); ++i)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(pos[3 * i + static_cast<size_t>(k)], static_cast<float>(clip.positions[i][k]));
    const std::vector<float> root = read_plain(file.get(), "clips/walk/root_translation", &dims);
    for (size_t i = 0; i < clip.motion.root_translations.size(); ++i)
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(root[3 * i + static_cast<size_t>(k)], static_cast<float>(clip.motion.root_translations[i][k]));
    const std::vector<float> jitter = read_plain(file.get(), "clips/walk/metrics/jitter", &dims);
    ASSERT_EQ(clip.metric_series.size(), 1u);
    EXPECT_EQ(jitter, clip.metric_series[0].second);

    // Filters as HDF5 reports them: shuffle, then deflate at the level.
    H5Handle ds(H5Dopen2(file.get(), "clips/walk/local_rotations", H5P_DEFAULT), H5Kind::kDataset);
    H5Handle dcpl(H5Dget_create_plist(ds.get()), H5Kind::kPlist);
    ASSERT_EQ(H5Pget_nfilters(dcpl.get()), 2);
    unsigned flags = 0, config = 0;
    size_t nvalues = 8;
    unsigned cd[8] = {};
    char name[64];
    EXPECT_EQ(H5Pget_filter2(dcpl.get(), 0, &flags, &nvalues, cd, sizeof name, name, &config), H5Z_FILTER_SHUFFLE);
    nvalues = 8;
    EXPECT_EQ(H5Pget_filter2(dcpl.get(), 1, &flags, &nvalues, cd, sizeof name, name, &config), H5Z_FILTER_DEFLATE);
    ASSERT_GE(nvalues, 1u);
    EXPECT_EQ(cd[0], static_cast<unsigned>(level));
    hsize_t chunk[3] = {};
    ASSERT_EQ(H5Pget_chunk(dcpl.get(), 3, chunk), 3);
    EXPECT_EQ(chunk[0], 1024u);
    // Every chunk is stored with all filters applied and is smaller than raw.
    for (const RawChunk& c : read_raw_chunks(ds.get(), kFrames, 1024, 3)) {
      EXPECT_EQ(c.mask, 0u);
      EXPECT_LT(c.bytes.size(), 1024 * nj * 4 * 4);
    }
  }
}

// Level 0 makes chunk i + 1 on a task while the writer thread stores chunk i, in buffers
// the writer thread keeps from dataset to dataset: datasets of several widths written
// one after another on four threads each read back exactly (a task filling its own
// thread's buffers instead would leave stale or zero chunks).
TEST(ChunkCodec, UncompressedDatasetsWrittenOnSeveralThreadsReadBackExactly) {
  ScratchDir dir;
  const std::string path = dir.path("raw_threads.h5");
  constexpr hsize_t kRows = 5000;
  const hsize_t widths[] = {124, 3, 93, 124, 7};
  std::vector<std::vector<float>> values;
  for (size_t d = 0; d < std::size(widths); ++d) values.push_back(wave(kRows * widths[d], 31 + d));
  {
    H5Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Kind::kFile);
    ASSERT_TRUE(file.valid());
    tbb::task_arena arena(4);
    arena.execute([&] {
      for (size_t d = 0; d < std::size(widths); ++d) {
        const hsize_t dims[2] = {kRows, widths[d]};
        const std::string name = "d" + std::to_string(d);
        const Status st = h5::write_f32(file.get(), name, dims, values[d].data(), 0, {path, "/" + name});
        ASSERT_TRUE(st.ok()) << st.to_string();
      }
    });
  }
  H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
  for (size_t d = 0; d < std::size(widths); ++d) {
    H5Handle ds(H5Dopen2(file.get(), ("d" + std::to_string(d)).c_str(), H5P_DEFAULT), H5Kind::kDataset);
    ASSERT_TRUE(ds.valid());
    std::vector<float> back(values[d].size(), -7.0f);
    ASSERT_GE(H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
    EXPECT_EQ(back, values[d]) << "dataset " << d;
  }
}

TEST(ChunkCodec, StoredChunksDoNotDependOnTheThreadCount) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  constexpr long long kFrames = 5000;
  const ClipRecord clip = make_full_clip("walk", skeleton, 5, kFrames);
  // Uncompressed, level 1 (the fast setting) and a middle level.
  for (const int level : {0, 1, 4}) {
    SCOPED_TRACE("level " + std::to_string(level));
    const std::string one = dir.path("one" + std::to_string(level) + ".h5");
    const std::string many = dir.path("many" + std::to_string(level) + ".h5");
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
      write_archive(one, level, clip, skeleton);
    }
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
      write_archive(many, level, clip, skeleton);
    }
    H5Handle a(H5Fopen(one.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
    H5Handle b(H5Fopen(many.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
    ASSERT_TRUE(a.valid() && b.valid());
    for (const char* name : {"clips/walk/local_rotations", "clips/walk/positions", "clips/walk/translations",
                             "clips/walk/root_translation"}) {
      H5Handle da(H5Dopen2(a.get(), name, H5P_DEFAULT), H5Kind::kDataset);
      H5Handle db(H5Dopen2(b.get(), name, H5P_DEFAULT), H5Kind::kDataset);
      H5Handle space(H5Dget_space(da.get()), H5Kind::kDataspace);
      const int rank = H5Sget_simple_extent_ndims(space.get());
      H5Handle dcpl(H5Dget_create_plist(da.get()), H5Kind::kPlist);
      std::vector<hsize_t> chunk(static_cast<size_t>(rank));
      ASSERT_EQ(H5Pget_chunk(dcpl.get(), rank, chunk.data()), rank);
      const std::vector<RawChunk> ca = read_raw_chunks(da.get(), kFrames, chunk[0], rank);
      const std::vector<RawChunk> cb = read_raw_chunks(db.get(), kFrames, chunk[0], rank);
      ASSERT_EQ(ca.size(), cb.size()) << name;
      EXPECT_GE(ca.size(), 2u) << name;
      for (size_t i = 0; i < ca.size(); ++i) EXPECT_EQ(ca[i].bytes, cb[i].bytes) << name << " chunk " << i;
    }
  }
}

}  // namespace
}  // namespace motionmill::io
