// Crash safety: an interrupted writer leaves only complete clips marked complete, and a
// resumed writer carries them over and yields the same clips as an uninterrupted run.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>

#include "io/hdf5/archive_reader.h"
#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(leak_sanitizer)
#define MOTIONMILL_TEST_LSAN 1
#endif
#elif defined(__SANITIZE_ADDRESS__)
#define MOTIONMILL_TEST_LSAN 1
#endif
#ifdef MOTIONMILL_TEST_LSAN
#include <sanitizer/lsan_interface.h>
#endif

namespace motionmill::io {
namespace {

// HDF5 1.10 leaks one object header (424 bytes) on its error path for a damaged header;
// not ours to free. Allocations made while this lives are not reported by LeakSanitizer.
// HDF5 first empties its free lists, or that header would be a block malloc'ed earlier
// (reported with the stack of whoever first allocated it).
struct IgnoreLeaksOfHdf5ErrorPaths {
  IgnoreLeaksOfHdf5ErrorPaths() {
    H5garbage_collect();
#ifdef MOTIONMILL_TEST_LSAN
    __lsan_disable();
#endif
  }
#ifdef MOTIONMILL_TEST_LSAN
  ~IgnoreLeaksOfHdf5ErrorPaths() { __lsan_enable(); }
#endif
};

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

ArchiveOptions options_with(bool resume, const std::string& hash = "cfg") {
  ArchiveOptions options;
  options.resume = resume;
  options.config_hash = hash;
  options.job_config = "[job]\nthreads = 2\n";
  return options;
}

std::vector<ClipRecord> four_clips(const Skeleton& skeleton) {
  std::vector<ClipRecord> clips;
  for (int i = 0; i < 4; ++i) clips.push_back(make_full_clip("clip" + std::to_string(i), skeleton, 100 + i, 20 + i));
  return clips;
}

// Writes `skeleton` and `clips` into `path`, then closes the archive (`finish`) or stops
// as a killed process would after its last flush, leaving `path`.partial. Call it through
// ASSERT_NO_FATAL_FAILURE.
void write_archive(const std::string& path, const Skeleton& skeleton, const std::vector<ClipRecord>& clips,
                   bool finish) {
  Result<ArchiveWriter> writer = ArchiveWriter::create(path, options_with(false));
  ASSERT_TRUE(writer.ok()) << writer.status().to_string();
  ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
  for (const ClipRecord& c : clips) ASSERT_TRUE(writer->write_clip(c).ok()) << c.name;
  if (finish) {
    ASSERT_TRUE(writer->close().ok());
  } else {
    writer->abandon();
  }
}

// Every dataset value and attribute that a reader sees, compared exactly.
void expect_same_clip(const ClipRecord& a, const ClipRecord& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.config_hash, b.config_hash);
  EXPECT_EQ(a.motion.fps, b.motion.fps);
  ASSERT_EQ(a.motion.local_rotations.size(), b.motion.local_rotations.size());
  for (size_t i = 0; i < a.motion.local_rotations.size(); ++i)
    ASSERT_EQ(a.motion.local_rotations[i].coeffs(), b.motion.local_rotations[i].coeffs()) << i;
  EXPECT_EQ(a.motion.root_translations, b.motion.root_translations);
  EXPECT_EQ(a.motion.joint_translations, b.motion.joint_translations);
  EXPECT_EQ(a.motion.translation_animated, b.motion.translation_animated);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.metrics, b.metrics);
  EXPECT_EQ(a.metric_series, b.metric_series);
  ASSERT_EQ(a.constraints.size(), b.constraints.size());
  for (size_t i = 0; i < a.constraints.size(); ++i) {
    EXPECT_EQ(a.constraints[i].type, b.constraints[i].type);
    EXPECT_EQ(a.constraints[i].joints, b.constraints[i].joints);
    EXPECT_EQ(a.constraints[i].series, b.constraints[i].series);
  }
}

void expect_same_archive(const std::string& a_path, const std::string& b_path) {
  Result<ArchiveReader> a = ArchiveReader::open(a_path);
  Result<ArchiveReader> b = ArchiveReader::open(b_path);
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  ASSERT_EQ(a->clip_names(), b->clip_names());
  ASSERT_EQ(a->skeleton_names(), b->skeleton_names());
  for (const std::string& name : a->clip_names()) {
    SCOPED_TRACE(name);
    Result<ClipRecord> ca = a->read_clip(name);
    Result<ClipRecord> cb = b->read_clip(name);
    ASSERT_TRUE(ca.ok()) << ca.status().to_string();
    ASSERT_TRUE(cb.ok()) << cb.status().to_string();
    expect_same_clip(*ca, *cb);
  }
  for (const char* attr : {"schema", "schema_version", "generator", "job_config"})
    EXPECT_EQ(*a->root_attribute(attr), *b->root_attribute(attr)) << attr;
}

TEST(ArchiveResume, CarriesOverCompleteClipsAfterACrashAndMatchesAnUninterruptedRun) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::vector<ClipRecord> clips = four_clips(skeleton);

  const std::string reference = dir.path("reference.h5");
  ASSERT_NO_FATAL_FAILURE(write_archive(reference, skeleton, clips, /*finish=*/true));

  const std::string path = dir.path("lib.h5");
  {
    Result<ArchiveWriter> writer = ArchiveWriter::create(path, options_with(false));
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer->write_clip(clips[static_cast<size_t>(i)]).ok());
    ASSERT_TRUE(writer->write_failure({"clip3", "clips/clip3.bvh", "transient failure"}).ok());
    writer->abandon();  // "crash": no close(), no rename
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  ASSERT_TRUE(std::filesystem::exists(path + ".partial"));
  {
    // The partial file itself is a readable archive with the three finished clips.
    Result<ArchiveReader> partial = ArchiveReader::open(path + ".partial");
    ASSERT_TRUE(partial.ok()) << partial.status().to_string();
    EXPECT_EQ(partial->clip_names().size(), 3u);
  }

  Result<ArchiveWriter> resumed = ArchiveWriter::create(path, options_with(true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_EQ(resumed->completed_clips(), (std::set<std::string>{"clip0", "clip1", "clip2"}));
  EXPECT_TRUE(resumed->warnings().empty()) << resumed->warnings().front();
  EXPECT_TRUE(resumed->write_skeleton("target", skeleton).ok()) << "carried skeleton: equal again is a no-op";
  EXPECT_FALSE(resumed->write_clip(clips[0]).ok()) << "a carried clip is not written twice";
  const Status s = resumed->write_clip(clips[3]);
  ASSERT_TRUE(s.ok()) << s.to_string();
  ASSERT_TRUE(resumed->close().ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial.tmp"));

  expect_same_archive(path, reference);
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_TRUE(reader->failures().empty()) << "failures are redone, not carried";
}

TEST(ArchiveResume, ResumesFromAFinishedArchiveAndSkipsEverythingDone) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::vector<ClipRecord> clips = four_clips(skeleton);
  const std::string path = dir.path("lib.h5");
  ASSERT_NO_FATAL_FAILURE(write_archive(path, skeleton, clips, /*finish=*/true));
  Result<ArchiveWriter> resumed = ArchiveWriter::create(path, options_with(true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_EQ(resumed->completed_clips().size(), 4u);
  ASSERT_TRUE(resumed->close().ok());
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(reader->clip_names().size(), 4u);
}

TEST(ArchiveResume, RedoesIncompleteClipsAndClipsOfAnotherConfig) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::vector<ClipRecord> clips = four_clips(skeleton);
  const std::string path = dir.path("lib.h5");
  ClipRecord other = clips[1];
  other.config_hash = "another-config";
  ASSERT_NO_FATAL_FAILURE(write_archive(path, skeleton, {clips[0], other}, /*finish=*/false));
  {
    // A clip group the killed writer had begun: datasets but no status attribute.
    const std::string partial = path + ".partial";
    const hid_t file = H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t g = H5Gcreate2(file, "/clips/clip2", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(g, 0);
    H5Gclose(g);
    H5Fclose(file);
  }
  Result<ArchiveWriter> resumed = ArchiveWriter::create(path, options_with(true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_EQ(resumed->completed_clips(), (std::set<std::string>{"clip0"}));
  ASSERT_EQ(resumed->warnings().size(), 1u);
  EXPECT_NE(resumed->warnings()[0].find("/clips/clip1"), std::string::npos) << resumed->warnings()[0];
  EXPECT_TRUE(resumed->write_clip(clips[1]).ok());
  EXPECT_TRUE(resumed->write_clip(clips[2]).ok());
  ASSERT_TRUE(resumed->close().ok());
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(reader->clip_names(), (std::vector<std::string>{"clip0", "clip1", "clip2"}));
  EXPECT_EQ(reader->read_clip("clip1")->config_hash, "cfg");
}

// Groups written by others (h5py, older tools) move attributes to dense storage after 8;
// HDF5 1.10.8's H5Ocopy crashes on dense variable-length string attributes, so such a
// clip is redone with a warning instead of copied.
TEST(ArchiveResume, RedoesAClipWhoseAttributesAreInDenseStorage) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = dir.path("lib.h5");
  ASSERT_NO_FATAL_FAILURE(write_archive(path, skeleton, {}, /*finish=*/false));
  {
    const std::string partial = path + ".partial";
    const hid_t file = H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t g = H5Gcreate2(file, "/clips/dense", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    const hid_t space = H5Screate(H5S_SCALAR);
    const std::vector<std::pair<std::string, std::string>> attrs = {
        {"status", "complete"}, {"config_hash", "cfg"}, {"skeleton", "target"}, {"a1", "x"}, {"a2", "x"},
        {"a3", "x"},           {"a4", "x"},           {"a5", "x"},            {"a6", "x"}, {"a7", "x"}};
    for (const auto& [name, value] : attrs) {
      const hid_t attr = H5Acreate2(g, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
      const char* ptr = value.c_str();
      H5Awrite(attr, type, &ptr);
      H5Aclose(attr);
    }
    H5Sclose(space);
    H5Tclose(type);
    H5Gclose(g);
    H5Fclose(file);
  }
  Result<ArchiveWriter> resumed = ArchiveWriter::create(path, options_with(true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_TRUE(resumed->completed_clips().empty());
  ASSERT_EQ(resumed->warnings().size(), 1u);
  EXPECT_NE(resumed->warnings()[0].find("/clips/dense: attributes in dense storage"), std::string::npos)
      << resumed->warnings()[0];
  ASSERT_TRUE(resumed->close().ok());
}

TEST(ArchiveResume, IgnoresAnUnreadablePartialWithAWarning) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  {
    std::ofstream garbage(path + ".partial", std::ios::binary);
    garbage << "this is not an HDF5 file, it is what a disk full of bad luck leaves behind";
  }
  Result<ArchiveWriter> resumed = ArchiveWriter::create(path, options_with(true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_TRUE(resumed->completed_clips().empty());
  ASSERT_EQ(resumed->warnings().size(), 1u);
  EXPECT_NE(resumed->warnings()[0].find("lib.h5.partial"), std::string::npos) << resumed->warnings()[0];
  ASSERT_TRUE(resumed->close().ok());
  EXPECT_TRUE(ArchiveReader::open(path).ok());
}

// A kill -9 while HDF5 writes metadata (in stress runs: during a clip's flush) can leave
// /clips unreadable (seen: "incorrect metadata checksum" on listing it). The resume then redoes those clips
// with a warning instead of refusing the job. Damage made here: one byte of /clips's
// object header flipped, so its checksum fails.
TEST(ArchiveResume, RedoesTheClipsOfAPartialWhoseClipsGroupIsDamaged) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::vector<ClipRecord> clips = four_clips(skeleton);
  const std::string path = dir.path("lib.h5");
  ASSERT_NO_FATAL_FAILURE(write_archive(path, skeleton, {clips[0], clips[1], clips[2]}, /*finish=*/false));
  const std::string partial = path + ".partial";
  haddr_t header = HADDR_UNDEF;
  {
    const hid_t f = H5Fopen(partial.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5O_info_t info;
    ASSERT_GE(H5Oget_info_by_name2(f, "clips", &info, H5O_INFO_BASIC, H5P_DEFAULT), 0);
    header = info.addr;
    H5Fclose(f);
  }
  {
    std::fstream file(partial, std::ios::binary | std::ios::in | std::ios::out);
    file.seekg(static_cast<std::streamoff>(header + 8));
    char byte = 0;
    file.read(&byte, 1);
    file.seekp(static_cast<std::streamoff>(header + 8));
    byte = static_cast<char>(byte ^ 0x5a);
    file.write(&byte, 1);
  }
  Result<ArchiveWriter> resumed = [&] {
    [[maybe_unused]] const IgnoreLeaksOfHdf5ErrorPaths ignore;
    return ArchiveWriter::create(path, options_with(true));
  }();
  ASSERT_TRUE(resumed.ok()) << resumed.status().to_string();
  EXPECT_TRUE(resumed->completed_clips().empty());
  ASSERT_EQ(resumed->warnings().size(), 1u);
  EXPECT_NE(resumed->warnings()[0].find("/clips"), std::string::npos) << resumed->warnings()[0];
  EXPECT_NE(resumed->warnings()[0].find("redone"), std::string::npos) << resumed->warnings()[0];
  ASSERT_TRUE(resumed->write_skeleton("target", skeleton).ok());
  for (const ClipRecord& c : clips) ASSERT_TRUE(resumed->write_clip(c).ok()) << c.name;
  ASSERT_TRUE(resumed->close().ok());
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  EXPECT_EQ(reader->clip_names().size(), 4u);
}

TEST(ArchiveResume, AnIncompleteClipIsReportedByTheReader) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const std::string path = dir.path("lib.h5");
  ASSERT_NO_FATAL_FAILURE(write_archive(path, skeleton, {}, /*finish=*/true));
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  H5Gclose(H5Gcreate2(file, "/clips/half", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Fclose(file);
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  Result<ClipRecord> half = reader->read_clip("half");
  ASSERT_FALSE(half.ok());
  EXPECT_NE(half.status().to_string().find(":/clips/half: error: clip is incomplete"), std::string::npos)
      << half.status().to_string();
}

}  // namespace
}  // namespace motionmill::io
