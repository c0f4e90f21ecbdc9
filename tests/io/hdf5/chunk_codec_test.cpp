// Parallel chunk compression (issue 7): our shuffle + deflate must give chunks that HDF5's
// standard filters undo, the datasets must declare those filters, and the stored bytes must
// not depend on the thread count.

#include <gtest/gtest.h>
#include <hdf5.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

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

TEST(ChunkCodec, OurChunkIsByteIdenticalToHdf5sFilterPipelineAndReadsBack) {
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
  // "hdf5": written by HDF5's own filters; "ours": our chunks through H5Dwrite_chunk.
  H5Handle theirs(H5Dcreate2(file.get(), "hdf5", H5T_IEEE_F32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                  H5Kind::kDataset);
  ASSERT_GE(H5Dwrite(theirs.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  H5Handle ours(H5Dcreate2(file.get(), "ours", H5T_IEEE_F32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                H5Kind::kDataset);
  for (hsize_t first = 0; first < kRows; first += kChunkRows) {
    std::vector<float> padded(kChunkRows * kCols, 0.0f);  // the last chunk is an edge chunk
    const hsize_t n = std::min(kChunkRows, kRows - first) * kCols;
    std::copy_n(values.begin() + static_cast<long>(first * kCols), n, padded.begin());
    Result<std::vector<std::uint8_t>> z = h5::encode_f32_chunk(padded, 1);
    ASSERT_TRUE(z.ok()) << z.status().to_string();
    const hsize_t offset[2] = {first, 0};
    ASSERT_GE(H5Dwrite_chunk(ours.get(), H5P_DEFAULT, 0, offset, z->size(), z->data()), 0);
  }
  // Decompressed by HDF5's shuffle + deflate filters: the same values.
  std::vector<float> back(values.size(), -7.0f);
  ASSERT_GE(H5Dread(ours.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
  EXPECT_EQ(back, values);
  // zlib's compress2 is what the deflate filter calls, so even the bytes agree.
  const std::vector<RawChunk> a = read_raw_chunks(theirs.get(), kRows, kChunkRows, 2);
  const std::vector<RawChunk> b = read_raw_chunks(ours.get(), kRows, kChunkRows, 2);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b[i].mask, 0u) << i;
    EXPECT_EQ(a[i].mask, 0u) << i;
    EXPECT_EQ(b[i].bytes, a[i].bytes) << "chunk " << i;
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

TEST(ChunkCodec, StoredChunksDoNotDependOnTheThreadCount) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  constexpr long long kFrames = 5000;
  const ClipRecord clip = make_full_clip("walk", skeleton, 5, kFrames);
  const std::string one = dir.path("one.h5"), many = dir.path("many.h5");
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    write_archive(one, 4, clip, skeleton);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
    write_archive(many, 4, clip, skeleton);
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

}  // namespace
}  // namespace motionmill::io
