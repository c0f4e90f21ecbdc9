// Every failure names the archive path and the HDF5 object, and carries HDF5's own reason.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "io/hdf5/archive_reader.h"
#include "io/hdf5/archive_summary.h"
#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

std::string write_one_clip_archive(const ScratchDir& dir, const Skeleton& skeleton) {
  const std::string path = dir.path("lib.h5");
  Result<ArchiveWriter> writer = ArchiveWriter::create(path, ArchiveOptions{});
  EXPECT_TRUE(writer.ok()) << writer.status().to_string();
  EXPECT_TRUE(writer->write_skeleton("target", skeleton).ok());
  EXPECT_TRUE(writer->write_clip(make_full_clip("walk", skeleton, 4, 24)).ok());
  EXPECT_TRUE(writer->close().ok());
  return path;
}

// 20 clips: /clips keeps its links in dense storage (a fractal heap indexed by a v2
// B-tree), which is listed in a child process (io/hdf5/h5_io.cpp).
std::string write_twenty_clip_archive(const ScratchDir& dir) {
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = dir.path("many.h5");
  Result<ArchiveWriter> writer = ArchiveWriter::create(path, ArchiveOptions{});
  EXPECT_TRUE(writer.ok()) << writer.status().to_string();
  EXPECT_TRUE(writer->write_skeleton("target", skeleton).ok());
  for (int i = 19; i >= 0; --i)
    EXPECT_TRUE(writer->write_clip(make_full_clip("clip" + std::to_string(i), skeleton, 2, 24)).ok());
  EXPECT_TRUE(writer->close().ok());
  return path;
}

TEST(ArchiveErrors, ADenseClipsGroupListsThroughTheChildProcess) {
  ScratchDir dir;
  const std::string path = write_twenty_clip_archive(dir);
  {  // the storage the child-process listing is for (raw API: nothing of the code under test)
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t clips = H5Gopen2(file, "clips", H5P_DEFAULT);
    H5G_info_t info;
    ASSERT_GE(H5Gget_info(clips, &info), 0);
    EXPECT_EQ(info.storage_type, H5G_STORAGE_TYPE_DENSE);
    H5Gclose(clips);
    H5Fclose(file);
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  std::vector<std::string> want;
  for (int i = 0; i < 20; ++i) want.push_back("clip" + std::to_string(i));
  std::sort(want.begin(), want.end());
  EXPECT_EQ(reader->clip_names(), want);
  EXPECT_TRUE(reader->read_clip("clip7").ok());
}

// Damage in /clips' link index (a v2 B-tree leaf, whose checksum then fails): opening the
// archive is an error that names /clips, not an archive that seems to have no clips.
TEST(ArchiveErrors, ADamagedClipsIndexIsAnErrorNotAnEmptyArchive) {
  ScratchDir dir;
  const std::string path = write_twenty_clip_archive(dir);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t leaf = bytes.find("BTLF");
  ASSERT_NE(leaf, std::string::npos) << "no v2 B-tree leaf: /clips is not in dense storage";
  ASSERT_EQ(bytes.find("BTLF", leaf + 4), std::string::npos) << "more than one leaf: which is /clips'?";
  bytes[leaf + 12] = static_cast<char>(bytes[leaf + 12] ^ 0x5a);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().context().dataset, "/clips") << reader.status().to_string();
  EXPECT_NE(reader.status().message().find("cannot list group members"), std::string::npos)
      << reader.status().to_string();
}

TEST(ArchiveErrors, ANonHdf5FileNamesThePathAndHdf5sReason) {
  ScratchDir dir;
  const std::string path = dir.path("notes.h5");
  {
    std::ofstream out(path);
    out << "HIERARCHY\nROOT Hips\n";
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), ErrorCode::kHdf5);
  EXPECT_EQ(reader.status().context().file, path);
  EXPECT_EQ(reader.status().context().dataset, "/");
  const std::string text = reader.status().to_string();
  EXPECT_EQ(text.rfind(path + ":/: error: cannot open archive: ", 0), 0u) << text;
  // The innermost message of the HDF5 error stack, not a generic one.
  EXPECT_NE(text.find("signature"), std::string::npos) << text;

  Result<std::string> summary = summarize_archive(path);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().context().file, path);
}

TEST(ArchiveErrors, AMissingFileIsAnHdf5ErrorNamingThePath) {
  ScratchDir dir;
  const std::string path = dir.path("missing.h5");
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().context().file, path);
  EXPECT_NE(reader.status().message().find("cannot open archive: "), std::string::npos)
      << reader.status().to_string();
}

TEST(ArchiveErrors, AnHdf5FileThatIsNotAnArchiveIsRejected) {
  ScratchDir dir;
  const std::string path = dir.path("other.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  H5Fclose(file);
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), ErrorCode::kBadStructure);
  EXPECT_NE(reader.status().message().find("not a motionmill archive"), std::string::npos);
}

TEST(ArchiveErrors, ANewerSchemaVersionIsUnsupported) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = write_one_clip_archive(dir, skeleton);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t attr = H5Aopen(file, "schema_version", H5P_DEFAULT);
  const int version = 2;
  H5Awrite(attr, H5T_NATIVE_INT, &version);
  H5Aclose(attr);
  H5Fclose(file);
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), ErrorCode::kUnsupported);
  EXPECT_NE(reader.status().message().find("schema_version 2"), std::string::npos) << reader.status().to_string();
}

// Replaces /clips/walk/local_rotations with a [24, J-1, 4] dataset through the raw API.
TEST(ArchiveErrors, AClipWhoseShapeDoesNotMatchItsSkeletonNamesTheDatasetAndBothShapes) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = write_one_clip_archive(dir, skeleton);
  const auto j = static_cast<hsize_t>(skeleton.num_joints());
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    ASSERT_GE(H5Ldelete(file, "/clips/walk/local_rotations", H5P_DEFAULT), 0);
    const hsize_t dims[3] = {24, j - 1, 4};
    std::vector<float> values(24 * (j - 1) * 4, 0.5f);
    const hid_t space = H5Screate_simple(3, dims, nullptr);
    const hid_t ds = H5Dcreate2(file, "/clips/walk/local_rotations", H5T_IEEE_F32LE, space, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(ds);
    H5Sclose(space);
    H5Fclose(file);
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  Result<ClipRecord> clip = reader->read_clip("walk");
  ASSERT_FALSE(clip.ok());
  const std::string expected = path + ":/clips/walk/local_rotations: error: shape [24," + std::to_string(j - 1) +
                               ",4], expected [24," + std::to_string(j) + ",4] (skeleton \"target\")";
  EXPECT_EQ(clip.status().to_string(), expected);
  EXPECT_EQ(clip.status().context().dataset, "/clips/walk/local_rotations");
}

TEST(ArchiveErrors, NonUnitStoredQuaternionsAreReportedWithFrameAndJoint) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = write_one_clip_archive(dir, skeleton);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t ds = H5Dopen2(file, "/clips/walk/local_rotations", H5P_DEFAULT);
    const hsize_t start[3] = {5, 2, 0}, count[3] = {1, 1, 4};
    const hid_t file_space = H5Dget_space(ds);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t mem_space = H5Screate_simple(3, count, nullptr);
    const float q[4] = {2.0f, 0.0f, 0.0f, 0.0f};
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_FLOAT, mem_space, file_space, H5P_DEFAULT, q), 0);
    H5Sclose(mem_space);
    H5Sclose(file_space);
    H5Dclose(ds);
    H5Fclose(file);
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  Result<ClipRecord> clip = reader->read_clip("walk");
  ASSERT_FALSE(clip.ok());
  const std::string text = clip.status().to_string();
  EXPECT_NE(text.find(path + ":/clips/walk: error: frame 5, joint \"j2\""), std::string::npos) << text;
}

TEST(ArchiveErrors, AClipReferringToAMissingSkeletonOrClipIsNamed) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = write_one_clip_archive(dir, skeleton);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(H5Ldelete(file, "/skeletons/target", H5P_DEFAULT), 0);
    H5Fclose(file);
  }
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  Result<ClipRecord> clip = reader->read_clip("walk");
  ASSERT_FALSE(clip.ok());
  EXPECT_NE(clip.status().to_string().find(":/clips/walk: error: clip refers to skeleton \"target\""),
            std::string::npos)
      << clip.status().to_string();
  Result<ClipRecord> none = reader->read_clip("nope");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().context().dataset, "/clips/nope");
}

TEST(ArchiveErrors, CreatingInAMissingDirectoryCarriesHdf5sReason) {
  ScratchDir dir;
  const std::string path = dir.path("no/such/dir/lib.h5");
  Result<ArchiveWriter> writer = ArchiveWriter::create(path, ArchiveOptions{});
  ASSERT_FALSE(writer.ok());
  EXPECT_EQ(writer.status().code(), ErrorCode::kHdf5);
  EXPECT_EQ(writer.status().context().file, path + ".partial");
  EXPECT_NE(writer.status().message().find("cannot create archive: "), std::string::npos)
      << writer.status().to_string();
}

}  // namespace
}  // namespace motionmill::io
