// The superblock extension's times: lookup3 against its published values and against the
// checksums HDF5 itself writes, the times set in a real archive (which HDF5 then still
// opens), and the refusals that leave a file alone.

#include "io/hdf5/header_times.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <stdlib.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

std::vector<std::uint8_t> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le(const std::vector<std::uint8_t>& b, size_t at, size_t n) {
  std::uint64_t v = 0;
  for (size_t i = 0; i < n; ++i) v |= std::uint64_t{b.at(at + i)} << (8 * i);
  return v;
}

// The four times of the superblock extension's header (version 2 superblock: its
// address at byte 20; version 2 object header: the times after "OHDR", version, flags).
std::vector<std::uint32_t> extension_times(const std::vector<std::uint8_t>& b) {
  const size_t ext = static_cast<size_t>(le(b, 20, 8));
  EXPECT_EQ(std::string(b.begin() + static_cast<long>(ext), b.begin() + static_cast<long>(ext) + 4),
            "OHDR");
  EXPECT_NE(b.at(ext + 5) & 0x20, 0) << "the extension stores no times";
  std::vector<std::uint32_t> t;
  for (int i = 0; i < 4; ++i) t.push_back(static_cast<std::uint32_t>(le(b, ext + 6 + 4 * i, 4)));
  return t;
}

bool hdf5_opens(const std::string& path) {
  H5E_BEGIN_TRY {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return false;
    H5Fclose(f);
  }
  H5E_END_TRY;
  return true;
}

// An archive as the job writes it (paged file space, so with an extension), one clip.
std::string write_archive(const test::ScratchDir& dir, const std::string& name) {
  const std::string path = dir.path(name);
  Result<ArchiveWriter> w = ArchiveWriter::create(path, ArchiveOptions{});
  EXPECT_TRUE(w.ok()) << w.status().to_string();
  const Skeleton skeleton = test::make_archive_skeleton();
  EXPECT_TRUE(w->write_skeleton("target", skeleton).ok());
  EXPECT_TRUE(w->write_clip(test::make_full_clip("walk", skeleton, 3)).ok());
  const Status closed = w->close();
  EXPECT_TRUE(closed.ok()) << closed.to_string();
  return path;
}

TEST(Lookup3, MatchesThePublishedValues) {
  // From lookup3.c's own self-test (hashlittle).
  EXPECT_EQ(lookup3_checksum({}), 0xdeadbeefu);
  const char* text = "Four score and seven years ago";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text),
                                            std::strlen(text));
  EXPECT_EQ(lookup3_checksum(bytes, 0), 0x17770551u);
  EXPECT_EQ(lookup3_checksum(bytes, 1), 0xcd628161u);
}

TEST(Lookup3, MatchesTheSuperblockChecksumHdf5Wrote) {
  const test::ScratchDir dir;
  const std::vector<std::uint8_t> b = file_bytes(write_archive(dir, "a.h5"));
  ASSERT_GE(b.size(), 48u);
  ASSERT_EQ(b[8], 2) << "superblock version";  // a version 3 one would lock a killed job's file
  EXPECT_EQ(lookup3_checksum({b.data(), 44}), le(b, 44, 4));
}

TEST(SuperblockExtensionTimes, TheArchiveCarriesItsCreatedTimeNotTheClock) {
  const test::ScratchDir dir;
  ASSERT_EQ(setenv("SOURCE_DATE_EPOCH", "1234567890", 1), 0);
  const std::string path = write_archive(dir, "a.h5");
  unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(extension_times(file_bytes(path)), std::vector<std::uint32_t>(4, 1234567890u));
  EXPECT_TRUE(hdf5_opens(path));
}

TEST(SuperblockExtensionTimes, SetsTheTimesAndReseals) {
  const test::ScratchDir dir;
  const std::string path = write_archive(dir, "a.h5");
  const std::vector<std::uint8_t> before = file_bytes(path);
  ASSERT_TRUE(set_superblock_extension_times(path, 7).ok());
  const std::vector<std::uint8_t> at7 = file_bytes(path);
  EXPECT_EQ(extension_times(at7), std::vector<std::uint32_t>(4, 7u));
  EXPECT_TRUE(hdf5_opens(path)) << "HDF5 checks the header's checksum when it reads it";
  // Only the times and the checksum changed.
  ASSERT_EQ(at7.size(), before.size());
  size_t changed = 0;
  for (size_t i = 0; i < at7.size(); ++i) changed += at7[i] != before[i];
  EXPECT_LE(changed, 20u);
  // The same time again gives the same bytes, whatever it was before.
  ASSERT_TRUE(set_superblock_extension_times(path, 4000000000u).ok());
  EXPECT_TRUE(hdf5_opens(path));
  ASSERT_TRUE(set_superblock_extension_times(path, 7).ok());
  EXPECT_EQ(file_bytes(path), at7);
}

TEST(SuperblockExtensionTimes, RefusesAHeaderWhoseChecksumDoesNotMatch) {
  const test::ScratchDir dir;
  const std::string path = write_archive(dir, "a.h5");
  std::vector<std::uint8_t> b = file_bytes(path);
  const size_t ext = static_cast<size_t>(le(b, 20, 8));
  b.at(ext + 6) ^= 1;  // one bit of a time, checksum left as it was
  put_bytes(path, b);
  const Status s = set_superblock_extension_times(path, 7);
  EXPECT_EQ(s.code(), ErrorCode::kBadStructure);
  EXPECT_NE(s.to_string().find("checksum"), std::string::npos) << s.to_string();
  EXPECT_NE(s.to_string().find(path), std::string::npos) << s.to_string();
  EXPECT_EQ(file_bytes(path), b) << "nothing is written";
}

TEST(SuperblockExtensionTimes, LeavesAFileWithoutExtensionAlone) {
  const test::ScratchDir dir;
  const std::string path = dir.path("plain.h5");
  const hid_t f =
      H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);  // superblock v0
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Fclose(f), 0);
  const std::vector<std::uint8_t> before = file_bytes(path);
  EXPECT_TRUE(set_superblock_extension_times(path, 7).ok());
  EXPECT_EQ(file_bytes(path), before);
}

TEST(SuperblockExtensionTimes, NamesTheFileThatIsNotHdf5OrMissing) {
  const test::ScratchDir dir;
  const std::string text = dir.path("notes.txt");
  put_bytes(text, std::vector<std::uint8_t>(100, 'x'));
  const Status s = set_superblock_extension_times(text, 7);
  EXPECT_EQ(s.code(), ErrorCode::kBadStructure);
  EXPECT_NE(s.to_string().find(text), std::string::npos) << s.to_string();
  const Status short_file = set_superblock_extension_times(dir.path("empty.h5"), 7);
  EXPECT_EQ(short_file.code(), ErrorCode::kIo) << short_file.to_string();
  put_bytes(dir.path("tiny.h5"), {0x89, 'H', 'D', 'F'});
  EXPECT_EQ(set_superblock_extension_times(dir.path("tiny.h5"), 7).code(),
            ErrorCode::kBadStructure);
}

}  // namespace
}  // namespace motionmill::io
