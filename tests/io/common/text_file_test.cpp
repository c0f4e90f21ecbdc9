// Whole-file reads (io/common/text_file.h): exact bytes at every size around the buffer's
// edges, the size limit, files that report no size, and one buffer per read (a file of the
// size it reports is not copied into a grown buffer).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "io/common/text_file.h"

namespace motionmill::io {
namespace {

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("motionmill_text_file_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

std::string random_text(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng());
  return s;
}

TEST(TextFile, ReadsExactBytesAtEverySizeWithOneBuffer) {
  TempDir dir;
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{65535}, std::size_t{65536},
                              std::size_t{65537}, std::size_t{1} << 20, (std::size_t{1} << 20) + 1,
                              std::size_t{3} << 20}) {
    const std::string bytes = random_text(n, n);
    const std::string path = dir.write("f" + std::to_string(n), bytes);
    Result<LargeVector<char>> got = read_file_bytes(path);
    ASSERT_TRUE(got.ok()) << got.status().to_string();
    ASSERT_EQ(got->size(), n);
    EXPECT_TRUE(std::equal(bytes.begin(), bytes.end(), got->begin())) << n;
    // Sized once from the file's size: no doubling (which copied the whole file).
    if (n > 0) {
      EXPECT_LE(got->capacity(), n + 1) << n;
    }
    Result<std::string> text = read_file(path);
    ASSERT_TRUE(text.ok()) << text.status().to_string();
    EXPECT_EQ(*text, bytes);
  }
}

TEST(TextFile, EnforcesTheSizeLimitAtItsEdge) {
  TempDir dir;
  const std::string path = dir.write("f", random_text(1000, 3));
  EXPECT_TRUE(read_file_bytes(path, 1000).ok());
  EXPECT_TRUE(read_file_bytes(path, 1001).ok());
  Result<LargeVector<char>> over = read_file_bytes(path, 999);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("limit of 999"), std::string::npos) << over.status().message();
}

TEST(TextFile, ReadsFilesThatReportNoSize) {
  // /proc files report size 0 and are read to their end.
  Result<LargeVector<char>> got = read_file_bytes("/proc/self/status");
  ASSERT_TRUE(got.ok()) << got.status().to_string();
  const std::string text(got->data(), got->size());
  EXPECT_EQ(text.rfind("Name:", 0), 0u) << text.substr(0, 40);
  EXPECT_NE(text.find("\nPid:"), std::string::npos);
}

TEST(TextFile, NamesMissingFilesAndDirectories) {
  TempDir dir;
  Result<LargeVector<char>> missing = read_file_bytes(dir.path("nope.bvh"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().to_string().find("nope.bvh"), std::string::npos) << missing.status().to_string();
  Result<LargeVector<char>> directory = read_file_bytes(dir.path(""));
  ASSERT_FALSE(directory.ok());
  EXPECT_NE(directory.status().message().find("directory"), std::string::npos) << directory.status().message();
}

}  // namespace
}  // namespace motionmill::io
